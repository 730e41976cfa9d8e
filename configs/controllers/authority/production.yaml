# AFS authority of a production superimposed-steering actuator (an electric motor and a
# harmonic drive in the column or rack): a few degrees of road-wheel correction at a few hundred
# degrees per second. The bench's default, because it is what a car can have.
max_angle_deg: 10.0      # our choice: road-wheel correction of production active front steering
max_rate_deg_s: 300.0    # our choice: road-wheel rate of a production superimposed-steering actuator
