# Franka Emika Panda with its hand, as simulated by cip_bt.sim.
# Units: metres, kilograms, seconds, newtons, radians.

# The URDF bundled with pybullet_data, referenced by its path inside that package.
urdf: franka_panda/panda.urdf

# PyBullet joint indices (the URDF's joint order).
arm_joints: [0, 1, 2, 3, 4, 5, 6]
finger_joints: [9, 10]
# The fixed joint between flange and hand: the wrist force-torque sensor.
sensor_joint: 8
# The tool centre point: between the fingertips.
tcp_frame: panda_grasptarget

# Cartesian impedance (Sect. 5.1 of the paper): k_trans = 1200 N/m, k_rot = 100 Nm/rad.
impedance:
  translational_stiffness: 1200.0
  rotational_stiffness: 100.0
  # Damping from the Cartesian mass matrix: D = zeta (L^1/2 K^1/2 + K^1/2 L^1/2).
  damping_ratio: 1.0
  # Joint posture spring acting in the nullspace of the end-effector task.
  nullspace_stiffness: 10.0
  nullspace_damping: 2.0
  # Damping of every joint, like a real arm's joint friction: it keeps the internal
  # motion near a wrist singularity in check.
  joint_damping: 1.0
  # Caps of the spring's pose error: a far or unreachable setpoint pulls with at
  # most 1200 N/m * 0.08 m = 96 N and 100 Nm/rad * 0.5 rad = 50 Nm.
  max_position_error: 0.08
  max_rotation_error: 0.5

# Joint torque limits of the arm [Nm] (the Panda's data sheet).
torque_limits: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
# A joint speed above this [rad/s] is taken as a simulation blow-up.
runaway_joint_speed: 8.0

# The setpoint moves towards a commanded target no faster than this, so a far
# target (a 10 cm jump, a 90 degree turn) gives a smooth motion.
setpoint:
  max_linear_speed: 0.6
  max_angular_speed: 2.0
  max_linear_acceleration: 4.0
  max_angular_acceleration: 12.0

gripper:
  max_width: 0.08
  # Speed of each finger [m/s] and the force limit of each finger [N] when closing.
  finger_speed: 0.05
  grasp_force: 30.0
  # Closed narrower than this [m], the gripper holds nothing.
  empty_width: 0.004
  # Width rate above which [m/s] the gripper counts as moving.
  moving_speed: 0.004
  # Open-width commands that change the width less than this [m] are ignored.
  width_deadband: 0.002
  # Once holding, the status stays "object held" until the width moves this far [m]
  # from where the fingers stopped (a slip) or the gripper opens: like a real gripper's
  # object-detected flag, it does not flicker while the held object rocks in the fingers.
  slip_width: 0.004

sensor:
  # First-order low-pass of the wrist wrench at the physics rate [Hz].
  cutoff_frequency: 15.0

physics:
  time_step: 0.001
  steps_per_tick: 20
  # Constraint solver iterations per step. From 20 down to 8 the sensing figures stay
  # put (load difference 4.89-4.90 N, width difference 1.98-2.01 cm over seeds 0-4, push
  # onto the occupied target 25 N); at 6 the load difference scatters (4.90-5.01 N) and
  # grasps settle later, at 4 a grasp fails. 10 costs 17 % less physics time than 20.
  solver_iterations: 10
