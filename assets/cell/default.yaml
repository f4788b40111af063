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
  # Collision geometry: "meshes" = the URDF's <collision> meshes (Universal Robots' own, convex)
  # as coal convex hulls, plus the scanner solid below. "capsules" = the earlier primitive model
  # (capsules in the DH link frames, inflated by collision.link_margin), kept only to measure the
  # mesh model against (bench/cell_bench.py, docs/cell.md): it does not enclose the real arm.
  geometry: meshes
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
  # The mount frame sits 0.125 m ahead of the flange; the camera's back face is at mount x =
  # -0.111 (the solid), so a 14 mm bracket plate separates it from the flange.
  T_flange_mount: {xyz: [0.0, 0.0, 0.125], rpy: [0.0, -90.0, 0.0]}
  # Optical centre relative to the mount (zivid-ros zivid_camera.xacro, Zivid 2+ M60/L110).
  optical_xyz: [0.049, 0.032, 0.0295]
  optical_yaw_deg: 2.5
  # Camera body, bracket and cable exit as boxes in the mount frame (sources in that file).
  solid: ../scanners/zivid2plus_m60.yaml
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
  link_margin: 0.010                    # security margin of robot-robot pairs (capsules: inflation)
  environment_margin: 0.010             # security margin of robot-vs-cell and robot-vs-object pairs
  cloud_margin: 0.015                   # inflation of the hull built from an observed point cloud
  # The self-collision matrix (an SRDF's disable_collisions): these pairs are never checked;
  # every other robot-robot pair and every robot-station pair is (station-station pairs never:
  # the station is one rigid design). Robot bodies: base shoulder upper_arm forearm wrist_1
  # wrist_2 wrist_3 camera; station: table turntable plate jaw object. "adjacent": the bodies
  # touch at their joint by design. "never": they cannot come within the margin for any
  # configuration inside the limits (or only where a checked pair collides too), by the reason
  # given, sampled in tests/cell/test_self_collision.py.
  disabled_pairs:
    - [base, shoulder, "adjacent (shoulder pan)"]
    - [shoulder, upper_arm, "adjacent (shoulder lift)"]
    - [upper_arm, forearm, "adjacent (elbow)"]
    - [forearm, wrist_1, "adjacent (wrist 1)"]
    - [wrist_1, wrist_2, "adjacent (wrist 2)"]
    - [wrist_2, wrist_3, "adjacent (wrist 3)"]
    - [wrist_3, camera, "adjacent (the bracket is bolted to the flange)"]
    - [base, table, "adjacent (the base is bolted to the table top)"]
    - [wrist_2, camera, "never: wrist 2 ends 48.6 mm behind the flange face, the scanner solid starts at it, and wrist 3 only turns about the flange axis"]
    - [shoulder, table, "never: it only turns about the base axis, 99 mm above the table top"]
    - [base, upper_arm, "never in a free configuration: within the margin only at shoulder lift 49..131 deg, where the upper arm is in the table (upper_arm-table is checked)"]
planner:
  # RRTConnect's budget per attempt in validity checks (~0.6 s on an idle core): a count, not
  # seconds, so the same query gives the same path on any machine and under any load
  max_checks: 8000
  solve_time_s: 10.0                     # a wall-clock safety cap only, far above the budget
  shortcut: true                         # OMPL's vertex reduction after a search (seeded too)
  attempts: 3
  # Dense check: between two checked samples no pair comes closer than its margin minus this
  # (conservative advancement with the motion bound of agents/cell/resolution.py); below both
  # margins, so the enclosing geometry cannot touch between checks (docs/cell.md).
  check_slack_m: 0.008
  # Its coarse pass: samples 2 (slack + this) apart keep every pair but the wrist's beyond its
  # margin plus this; a piece next to one that does not is checked at the fine spacing.
  coarse_margin_m: 0.040
  # The same for the wrist's own pairs (forearm, wrist links, scanner; samples 2 (slack + this)
  # apart under their bound): under wrist 1-wrist 3's 11.5-14 mm beyond the link margin.
  wrist_coarse_margin_m: 0.010
  sample_dt_s: 0.02                      # output sampling of the timed trajectory
  # Joint values at which every configuration collides (a path cannot cross them): shoulder lift
  # 90 deg (and -270) points the upper arm straight down into the table for every pan angle;
  # tests/cell/test_joint_ranges.py shows it for every pan at 0.5 deg steps with the mesh depth.
  joint_walls_deg:
    - {joint: 1, deg: 90.0}
