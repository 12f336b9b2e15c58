fcbt_lab: 1
name: iiwa + WSG-50 + RealSense cell
# A template for the real cell: fill in the addresses, the camera's serial number and the hand-eye
# calibration of your cell. Check it with: fcbt run TREE --robot labs/iiwa_cell.yaml --dry-run
arm:
  driver: sunrise
  listen_host: 0.0.0.0         # the PC's address on the robot network; the Sunrise application connects here
  port: 30001
  connect_timeout_s: 60
  cartesian_velocity_m_s: 0.02 # start slow
  motion: blocking
  # lower and insert in Cartesian impedance (N/m along the tool's x, y, z; Nm/rad about them), so that a
  # part meeting its mate slides into line; leave out for position control
  impedance_n_m: [1500, 1500, 4000]
  impedance_nm_rad: [200, 200, 200]
gripper: {host: 192.168.1.20, port: 1000}
camera: {serial_number: "123456789012", width: 320, height: 240, fps: 30}
T_tcp_cam: {translation_m: [0.0, 0.05, -0.097], rotation_xyzw: [0.0, 0.0, 1.0, 0.0]}
limits:
  max_step_translation_m: 0.01
  max_step_rotation_rad: 0.05
  workspace_min_base_m: [0.35, -0.35, 0.05]
  workspace_max_base_m: [0.80, 0.35, 0.60]
