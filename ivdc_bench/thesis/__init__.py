"""The reference thesis beside our bench: its published values, the comparison and findings, the
plant's calibration on its characterization, and the model card."""
