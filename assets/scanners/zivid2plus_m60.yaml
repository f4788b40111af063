# Zivid 2+ M60 structured-light camera. Sources and assumptions: README.md in this folder.
name: zivid2plus_m60
focus_distance_m: 0.6                 # source: zivid-isaac-sim camera model
resolution_px: [2448, 2048]           # source: zivid-isaac-sim camera model
focal_length_px: [2481.0, 2481.0]     # source: zivid-isaac-sim camera model; 52.5 x 44.9 deg FOV
principal_point_px: [1223.5, 1023.5]  # ASSUMPTION: the image centre
binning: 4                            # simulation setting: 612 x 512 rays; 8 is the training speed
projector_translation_m: [0.112, 0.0, 0.0]  # ASSUMPTION: ~0.111-0.112 m baseline along camera x
working_distance_m: [0.35, 1.1]       # ASSUMPTION: commonly quoted, not verified
incidence_limit_deg: 75.0             # ASSUMPTION: diffuse metal returns light up to ~75 deg
depth_noise_sigma_m: 0.0001           # ~0.08 mm temporal noise at 0.6 m (third-party), rounded up
