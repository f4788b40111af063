# Zivid 2 M70 structured-light camera. Sources and assumptions: README.md in this folder.
name: zivid2_m70
focus_distance_m: 0.7                 # source: zivid-isaac-sim camera model
resolution_px: [1944, 1200]           # source: zivid-isaac-sim camera model
focal_length_px: [1785.0, 1785.0]     # source: zivid-isaac-sim camera model; 57.1 x 37.2 deg FOV
principal_point_px: [971.5, 599.5]    # ASSUMPTION: the image centre
binning: 4                            # simulation setting: 486 x 300 rays
projector_translation_m: [0.1112, 0.0, 0.0097]  # source: zivid-isaac-sim M70 [111.2, 0, 9.7] mm
working_distance_m: [0.3, 1.2]        # ASSUMPTION: not verified
incidence_limit_deg: 75.0             # ASSUMPTION: as for the M60
depth_noise_sigma_m: 0.0001           # ASSUMPTION: same order as the M60
