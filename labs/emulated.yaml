fcbt_lab: 1
name: emulated iiwa cell
# The real drivers against emulators of the devices, on loopback, in the simulated grasp world: the
# Sunrise application connects to the arm port, the WSG-50 listens on the gripper port, the RealSense
# is an emulated device whose frames are the wrist renders through the sensor model.
arm:
  driver: sunrise
  port: 0                      # 0: a free port (emulated cells only)
  cartesian_velocity_m_s: 0.1
  motion: blocking
  # every motion in Cartesian impedance, as stiff as the simulated arm (robosuite's OSC gains over the
  # iiwa's inertia at its start pose: about 1.5 kN/m across the tool, 4.4 kN/m along it), so that a ring
  # meeting its peg or a block its hole can slide into line; leave these out for position control
  impedance_n_m: [1500, 1500, 4000]
  impedance_nm_rad: [200, 200, 200]
gripper: {host: 127.0.0.1, port: 0}
# the emulated world renders in real time on the CPU, slower on a loaded machine: frames up to 1 s old are
# accepted and one is waited for up to 3 s (a real camera: 0.25 s and 1 s)
camera: {serial_number: "000000000000", width: 320, height: 240, fps: 30, max_frame_age_s: 1.0, read_timeout_ms: 3000}
# the simulated wrist camera's mounting, as a hand-eye calibration would find it
T_tcp_cam: {translation_m: [0.0, 0.05, -0.097], rotation_xyzw: [0.0, 0.0, 1.0, 0.0]}
# the simulated iiwa's limits and workspace (those of fcbt run --sim)
limits:
  max_step_translation_m: 0.03
  max_step_rotation_rad: 0.1745
  workspace_min_base_m: [0.2, -0.5, -0.1]
  workspace_max_base_m: [1.0, 0.5, 0.6]
emulate: {world: grasp, seed: 0, sensor: sr300}
