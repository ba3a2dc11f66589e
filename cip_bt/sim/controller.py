"""Cartesian impedance torque control of the arm, with pinocchio for the dynamics.

The control law::

    tau = J^T (Lambda a_d + K e + D (v_d - J qdot)) + n(q, qdot)
          + P (k_n (q_n - q) - d_n qdot) - d_j qdot

with ``e`` the pose error (position difference and the SO(3) logarithm of
``R_d R^T``, both in the world frame), ``v_d`` and ``a_d`` the setpoint's velocity
and acceleration (the inertial feedforward makes the error dynamics
``Lambda e'' + D e' + K e = -F_ext``: the arm follows a moving setpoint like a spring
pulled along, not lagging by its own inertia), ``n`` the
gravity and Coriolis terms, and ``P = I - J^T Lambda J M^-1`` the dynamically
consistent nullspace projector of the posture spring, and ``d_j`` a small joint
damping (like a real arm's joint friction) that keeps the internal motion of a
near-singular wrist in check, where the projected terms vanish. The damping comes
from the
Cartesian mass matrix ``Lambda = (J M^-1 J^T)^-1``,
``D = zeta (Lambda^1/2 K^1/2 + K^1/2 Lambda^1/2)``, which stays stable at
k_trans = 1200 N/m and k_rot = 100 Nm/rad where a constant damping does not.
The spring's pose error is capped (``max_position_error``, ``max_rotation_error``),
so an unreachable or far setpoint pulls with a bounded force instead of a torque
that throws the arm around; torques are clipped to the joint limits.

Evaluation. The law is applied at every 1 kHz physics step. At the start of each
50 Hz tick, one pinocchio pass (``computeRNEADerivatives``: kinematics, Jacobians,
mass matrix, gravity and Coriolis terms and their derivatives)
evaluates everything at the current state; within the tick the law is applied in
its first-order expansion around that state,
``tau = base[k] - G @ [q - q_0; qdot]`` (arm joints), where ``G`` holds the stiffness
``J^T K J``, the damping ``J^T D J``, the posture terms and the derivatives of
``n(q, qdot)``, and ``base[k]`` follows the setpoint along the tick. The joints move
less than a few hundredths of a radian in a tick, so the expansion differs from the
full law by a fraction of a newton metre (the tests bound it along a fast
demonstration: at most 0.6 Nm, 0.03 Nm on average), while a step costs one
matrix-vector product
instead of a full dynamics pass. :meth:`ImpedanceController.exact_torque` evaluates
the full law at one state, for checks and for the benchmark.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

from cip_bt.sim.config import ImpedanceParams

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
# Floor of the eigenvalues of J M^-1 J^T [1/kg, 1/(kg m^2)]: caps the Cartesian mass
# near singularities at 100 kg (100 kg m^2), where it would otherwise explode.
_MIN_EIGENVALUE = 1e-2
_ARM = 7
_DOF = 9


class ImpedanceController:
    """Computes arm torques from joint states and a Cartesian setpoint.

    The pinocchio model holds the whole robot (7 arm joints and 2 finger joints);
    the controller drives the arm joints, the gripper drives the fingers. Call
    :meth:`begin_tick` once per tick with the state and the tick's setpoint motion,
    then :meth:`step_torque` at each physics step.

    Args:
        model: pinocchio model of the robot, arm joints first, then the fingers.
        tcp_frame: name of the controlled frame.
        params: gains.
        torque_limits: arm torque limits [Nm], shape (7,).
    """

    def __init__(
        self,
        *,
        model: pin.Model,
        tcp_frame: str,
        params: ImpedanceParams,
        torque_limits: np.ndarray,
    ) -> None:
        if not model.existFrame(tcp_frame):
            raise ValueError(f"tcp_frame {tcp_frame!r} is not a frame of the robot model")
        if model.nv != _DOF:
            raise ValueError(f"expected a model with {_DOF} joints, got {model.nv}")
        self.model = model
        self.data = model.createData()
        self.frame_id = model.getFrameId(tcp_frame)
        self.params = params
        self.torque_limits = np.asarray(torque_limits, dtype=np.float64)
        self._lower = -self.torque_limits
        self.cartesian_stiffness = np.array(
            [params.translational_stiffness] * 3 + [params.rotational_stiffness] * 3
        )
        # zeta K^1/2, the factor of the damping law.
        self._damping_root = params.damping_ratio * np.sqrt(self.cartesian_stiffness)
        self.posture = np.zeros(_ARM)
        self.gravity_only = False
        self.damping = np.zeros((6, 6))
        self.projector = np.eye(_ARM)
        self.cartesian_mass = np.eye(6)
        self._identity = np.eye(_ARM)
        self._joint_damping = params.joint_damping * self._identity
        # Acts on the arm's [q; qdot] (14,); the fingers' motion within a tick is ignored.
        self._gain = np.zeros((_ARM, 2 * _ARM))
        self._gain_q = self._gain[:, :_ARM]
        self._gain_v = self._gain[:, _ARM:]
        # The rows of base (one per step) as separate arrays: indexing a list is cheaper.
        self._base_rows: list[np.ndarray] = [np.zeros(_ARM)]
        self._tau = np.zeros(_ARM)
        self._zero_acceleration = np.zeros(_DOF)

    def _saturation(self, error: np.ndarray) -> np.ndarray:
        return _saturation(
            error, max_position=self.params.max_position_error,
            max_rotation=self.params.max_rotation_error,
        )

    def _spring_stiffness(self, error: np.ndarray) -> np.ndarray:
        """The Cartesian stiffness (6,) for ``error``, scaled down where it is capped.

        The unscaled stiffness itself is returned when nothing is capped (the usual
        case), so it must not be modified.
        """
        p = self.params
        e = error.tolist()
        if (
            math.hypot(e[0], e[1], e[2]) <= p.max_position_error
            and math.hypot(e[3], e[4], e[5]) <= p.max_rotation_error
        ):
            return self.cartesian_stiffness
        return self.cartesian_stiffness * self._saturation(error)

    def set_gravity_only(self, enabled: bool) -> None:
        """Zero stiffness (gravity compensation with a little damping) or impedance."""
        self.gravity_only = bool(enabled)

    # ------------------------------------------------------------ kinematics
    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the TCP position (3,) and rotation matrix (3, 3) for configuration q (9,)."""
        pin.forwardKinematics(self.model, self.data, q)
        placement = pin.updateFramePlacement(self.model, self.data, self.frame_id)
        return placement.translation.copy(), placement.rotation.copy()

    def frame_jacobian(self, q: np.ndarray) -> np.ndarray:
        """Return the TCP Jacobian (6, 9) in the world-aligned frame at the TCP."""
        return pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, _LWA)

    # --------------------------------------------------------------- dynamics
    def _terms(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, ...]:
        """One dynamics pass at (q, v): TCP position, rotation, arm Jacobian, n(q, v).

        The RNEA derivatives at zero acceleration also leave the kinematics, the joint
        Jacobians, the mass matrix (upper triangle) and ``n(q, v)`` in ``data``.
        """
        model, data = self.model, self.data
        pin.computeRNEADerivatives(model, data, q, v, self._zero_acceleration)
        placement = pin.updateFramePlacement(model, data, self.frame_id)
        jac = pin.getFrameJacobian(model, data, self.frame_id, _LWA)[:, :_ARM]
        self._update_damping(jac)
        return placement.translation.copy(), placement.rotation.copy(), jac, data.tau[:_ARM]

    def _update_damping(self, jac: np.ndarray) -> None:
        """Cartesian mass matrix, damping and nullspace projector from the last pass."""
        # M^-1 J^T by Cholesky from the upper triangle, the one pinocchio fills. LAPACK
        # directly: numpy.linalg's checks cost more than the work on 7x7 matrices.
        _, minv_jt, info = lapack.dposv(self.data.M[:_ARM, :_ARM], jac.T, lower=0)
        if info:
            raise np.linalg.LinAlgError(f"the arm's mass matrix is not positive definite ({info})")
        # ndarray.dot costs half of @ on arrays this small; the tick is made of them.
        w, vecs, info = lapack.dsyevd(jac.dot(minv_jt), compute_v=1, lower=1)
        if info:
            raise np.linalg.LinAlgError(f"no eigenvalues of J M^-1 J^T ({info})")
        jac_minv = minv_jt.T
        np.maximum(w, _MIN_EIGENVALUE, out=w)
        # V W^-1/2: its outer products give Lambda^1/2 = V W^-1/2 V^T and Lambda.
        scaled = vecs / np.sqrt(w)
        root_lam = scaled.dot(vecs.T)
        lam = scaled.dot(scaled.T)
        # zeta (Lambda^1/2 K^1/2 + K^1/2 Lambda^1/2) with Lambda^1/2 symmetric.
        half = root_lam * self._damping_root
        self.damping = half + half.T
        self.projector = self._identity - jac.T.dot(lam.dot(jac_minv))
        self.cartesian_mass = lam

    def exact_torque(
        self,
        q: np.ndarray,
        v: np.ndarray,
        *,
        position_d: np.ndarray,
        rotation_d: np.ndarray,
        velocity_d: np.ndarray,
        acceleration_d: np.ndarray,
    ) -> np.ndarray:
        """The full control law at one state (q (9,), v (9,)), clipped; shape (7,)."""
        p = self.params
        position, rotation, jac, nle = self._terms(q, v)
        if self.gravity_only:
            tau = nle - p.nullspace_damping * v[:_ARM]
        else:
            error = np.concatenate([position_d - position, pin.log3(rotation_d @ rotation.T)])
            error *= self._saturation(error)
            wrench = (
                self.cartesian_mass @ acceleration_d
                + self.cartesian_stiffness * error
                + self.damping @ (velocity_d - jac @ v[:_ARM])
            )
            posture = p.nullspace_stiffness * (self.posture - q[:_ARM])
            posture -= p.nullspace_damping * v[:_ARM]
            tau = (
                jac.T @ wrench + nle + self.projector @ posture - p.joint_damping * v[:_ARM]
            )
        return np.clip(tau, self._lower, self.torque_limits)

    def begin_tick(
        self,
        q: np.ndarray,
        v: np.ndarray,
        *,
        position_d: np.ndarray,
        rotation_d: np.ndarray,
        steps: np.ndarray,
        velocity_d: np.ndarray,
        acceleration_d: np.ndarray,
    ) -> None:
        """Expand the law around the state (q (9,), v (9,)) at the start of a tick.

        Args:
            q: joint positions, arm then fingers.
            v: joint velocities, same order.
            position_d: the setpoint position at the start of the tick (3,).
            rotation_d: the setpoint orientation at the start of the tick (3, 3).
            steps: the setpoint's displacement from there at each physics step of the
                tick, (substeps, 6) [linear; rotation vector].
            velocity_d: the setpoint velocity (6,).
            acceleration_d: the setpoint acceleration (6,).
        """
        p = self.params
        position, rotation, jac, nle = self._terms(q, v)
        q_arm, v_arm = q[:_ARM], v[:_ARM]
        if self.gravity_only:
            self._gain.fill(0.0)
            self._gain_v[:] = p.nullspace_damping * self._identity
            # base[k] holds + G @ [q_0; 0] (zero here), so a step needs only G @ [q; qdot].
            self._base_rows = [nle.copy()] * len(steps)
            return
        error = np.concatenate([position_d - position, pin.log3(rotation_d.dot(rotation.T))])
        # A saturated spring pulls with constant force: scale the stiffness for the tick.
        stiffness = self._spring_stiffness(error)
        jac_k = jac.T * stiffness
        projector = self.projector
        posture_k = p.nullspace_stiffness * projector
        # First-order change of n(q, qdot) = C(q, qdot) qdot + g(q) over the tick.
        n_q = self.data.dtau_dq[:_ARM, :_ARM]
        n_v = self.data.dtau_dv[:_ARM, :_ARM]
        gain_q, gain_v = self._gain_q, self._gain_v
        np.subtract(jac_k.dot(jac), n_q, out=gain_q)
        gain_q += posture_k
        np.subtract(jac.T.dot(self.damping).dot(jac), n_v, out=gain_v)
        gain_v += p.nullspace_damping * projector
        gain_v += self._joint_damping
        # The wrench of spring, damper and inertia at the start of the tick.
        wrench = stiffness * error
        wrench += self.damping.dot(velocity_d)
        wrench += self.cartesian_mass.dot(acceleration_d)
        constant = jac.T.dot(wrench)
        constant += nle
        constant -= n_v.dot(v_arm)
        constant += posture_k.dot(self.posture - q_arm)
        # base[k] holds + G @ [q_0; 0], so that a step needs only G @ [q; qdot].
        constant += gain_q.dot(q_arm)
        base = steps.dot(jac_k.T)
        base += constant
        self._base_rows = list(base)

    def step_torque(self, k: int, qv: np.ndarray) -> list[float]:
        """Arm torques for physics step ``k`` of the tick, as a list for PyBullet.

        Args:
            k: the step's index within the tick.
            qv: the arm's joint positions and velocities stacked, shape (14,).
        """
        tau = self._tau
        self._gain.dot(qv, out=tau)
        np.subtract(self._base_rows[k], tau, out=tau)
        np.maximum(tau, self._lower, out=tau)
        np.minimum(tau, self.torque_limits, out=tau)
        return tau.tolist()


def _saturation(error: np.ndarray, *, max_position: float, max_rotation: float) -> np.ndarray:
    """Per-component stiffness scale (6,) that caps the spring's pose error."""
    scale = np.ones(6)
    e = error.tolist()
    distance = math.hypot(e[0], e[1], e[2])
    angle = math.hypot(e[3], e[4], e[5])
    if distance > max_position:
        scale[:3] = max_position / distance
    if angle > max_rotation:
        scale[3:] = max_rotation / angle
    return scale


def solve_ik(
    controller: ImpedanceController,
    *,
    position: np.ndarray,
    rotation: np.ndarray,
    seed: np.ndarray,
    tolerance: float = 1e-6,
    max_iterations: int = 200,
) -> np.ndarray:
    """Arm joint angles (7,) that put the TCP at ``position`` and ``rotation``.

    Damped least squares from ``seed`` (9,), a full configuration whose finger
    positions are kept; the result is clipped to the joint limits.

    Raises:
        ValueError: no solution within ``max_iterations``.
    """
    model = controller.model
    q = np.array(seed, dtype=np.float64)
    lower = model.lowerPositionLimit
    upper = model.upperPositionLimit
    error = np.zeros(6)
    for _ in range(max_iterations):
        p, r = controller.forward(q)
        error[:3] = position - p
        error[3:] = pin.log3(rotation @ r.T)
        if np.linalg.norm(error) < tolerance:
            return q[:_ARM].copy()
        jac = controller.frame_jacobian(q)[:, :_ARM]
        step = jac.T @ np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(6), error)
        q[:_ARM] = np.clip(q[:_ARM] + step, lower[:_ARM], upper[:_ARM])
    raise ValueError(
        f"no joint configuration reaches position {np.round(position, 3).tolist()} "
        f"(remaining error {np.linalg.norm(error):.2e})"
    )
