# Zivid 2+ M130 structured-light camera. Sources and assumptions: README.md in this folder.
name: zivid2plus_m130
focus_distance_m: 1.3                 # source: zivid-isaac-sim camera model
resolution_px: [2448, 2048]           # source: zivid-isaac-sim camera model
focal_length_px: [4028.0, 4028.0]     # source: zivid-isaac-sim camera model; 33.8 x 28.5 deg FOV
principal_point_px: [1223.5, 1023.5]  # ASSUMPTION: the image centre
binning: 4                            # simulation setting: 612 x 512 rays
projector_translation_m: [0.112, 0.0, 0.0]  # ASSUMPTION: same baseline as the other models
working_distance_m: [0.8, 2.0]        # ASSUMPTION: commonly quoted, not verified
incidence_limit_deg: 75.0             # ASSUMPTION: as for the M60
depth_noise_sigma_m: 0.0002           # ASSUMPTION: noise grows with distance; twice the M60
