# The inspection station as data (sources and assumptions: assets/cell/README.md, docs/cell.md).
# Lengths in metres, angles in degrees. All poses are given as xyz + rpy (roll-pitch-yaw, fixed
# axes x-y-z, as in URDF). The base frame is UR's DH base: z up, at the bottom of the robot's
# mounting flange, which sits on the table top (table top at base z = 0).
robot:
  urdf: ../ur10e/ur10e.urdf          # relative to this file
  # Home: camera 0.6 m from the look-at point, phi 90, theta 40 deg (computed with Cell.reach).
  home_deg: [22.8, -61.0, -111.4, -60.7, 73.2, 108.0]
  # UR publishes no acceleration limits; assumed value, see docs/cell.md.
  acceleration_deg_s2: [200.0, 200.0, 300.0, 300.0, 300.0, 300.0]
  # Link collision primitives: capsules between two points of the link's DH frame, radius of
  # the real housing or tube (before the margin below); the cylinder of the fixed base.
  capsules:
    - {link: shoulder_link, p0: [0.0, 0.0, 0.05], p1: [0.0, 0.0, 0.17], radius: 0.080}
    - {link: upper_arm_link, p0: [0.0, 0.0, -0.04], p1: [0.0, 0.0, 0.15], radius: 0.080}
    - {link: upper_arm_link, p0: [-0.09, 0.0, 0.176], p1: [-0.53, 0.0, 0.176], radius: 0.060}
    - {link: upper_arm_link, p0: [-0.6127, 0.0, 0.09], p1: [-0.6127, 0.0, 0.21], radius: 0.065}
    - {link: forearm_link, p0: [-0.07, 0.0, 0.045], p1: [-0.52, 0.0, 0.045], radius: 0.048}
    - {link: wrist_1_link, p0: [0.0, 0.0, 0.08], p1: [0.0, 0.0, 0.17], radius: 0.046}
    - {link: wrist_2_link, p0: [0.0, 0.0, -0.045], p1: [0.0, 0.0, 0.075], radius: 0.046}
    - {link: wrist_3_link, p0: [0.0, 0.0, -0.045], p1: [0.0, 0.0, 0.09], radius: 0.046}
  base_cylinder: {radius: 0.095, height: 0.10}
camera:
  # Zivid 2+ M60 on a back-plate bracket: mount frame in the ROS body convention (x forward
  # along the view, y left, z up). x_mount = z_flange, z_mount = -x_flange.
  T_flange_mount: {xyz: [0.0, 0.0, 0.125], rpy: [0.0, -90.0, 0.0]}
  # Optical centre relative to the mount (zivid-ros zivid_camera.xacro, Zivid 2+ M60/L110).
  optical_xyz: [0.049, 0.032, 0.0295]
  optical_yaw_deg: 2.5
  body_size: [0.165, 0.226, 0.086]     # depth (x) x width (y) x height (z) of the housing
  body_centre: [-0.0285, 0.0, 0.0295]  # in the mount frame: front glass 5 mm ahead of the optics
table:
  size: [2.0, 1.4, 0.05]               # box, top face at z = 0
  centre: [0.45, 0.0, -0.025]
turntable:
  # T_base_turntable: centre of the top face; yaw 90 deg makes turntable +y point at the robot.
  # 1.0 m (not 0.8-0.9): at 0.9 m the centre of the action box (phi 90, theta 45, r 0.73 m) put
  # the wrist inside the base's unreachable cylinder; at 1.0 m 93 % of the central half of the
  # action box is reachable (81 % at 0.9 m), measured with Cell.reach (docs/cell.md).
  xyz: [1.00, 0.0, 0.10]
  rpy: [0.0, 0.0, 90.0]
  radius: 0.20
  height: 0.10                          # cylinder from the table top to the top face
clamp:
  plate_size: [0.30, 0.16, 0.02]        # vise base plate on the turntable; the object rests on it
  jaw_size: [0.06, 0.025, 0.045]        # x (along the motor axis) x y (thickness) x z (height)
  jaw_gap: 0.09                         # inner jaw distance [m] without an object
  jaws_follow_object: true              # jaws close on the object's y extent in set_object
object:
  T_turntable_object0: {xyz: [0.0, 0.0, 0.02], rpy: [0.0, 0.0, 0.0]}
collision:
  link_margin: 0.010                    # added to every robot and camera primitive
  environment_margin: 0.010             # security margin of robot-vs-cell and robot-vs-object pairs
  cloud_margin: 0.015                   # inflation of the hull built from an observed point cloud
planner:
  solve_time_s: 0.5
  simplify_time_s: 0.05
  attempts: 2
  check_step_deg: 1.0                    # dense re-check: at most this per joint between checks
  sample_dt_s: 0.02                      # output sampling of the timed trajectory
