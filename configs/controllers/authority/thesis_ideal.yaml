# AFS authority of the thesis's steer-by-wire assumption (section 4.6): the correction is
# limited only by a large angle and an actuator far faster than the car. For reproducing the
# thesis; not a production actuator.
max_angle_deg: 30.0      # our choice: a large road-wheel correction, the thesis gives no limit
max_rate_deg_s: 1000.0   # our choice: faster than any yaw transient of the SwD (the thesis has no rate limit)
