"""The DASMR goal-reaching environment of the paper, on PyBullet."""

from __future__ import annotations

import math
import time
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from dasmr.envs import reward as reward_module
from dasmr.envs.config import EnvConfig
from dasmr.envs.goals import sample_goal, validate_goal
from dasmr.envs.success import goal_reached, is_success
from dasmr.robot.actuation import slew
from dasmr.robot.kinematics import SaturatedCommand, wheel_commands
from dasmr.sim.world import RobotState, World

OBSERVATION_LABELS = (
    "x_c [m]",
    "y_c [m]",
    "x_d [m]",
    "y_d [m]",
    "theta_c [rad]",
    "omega_l [rad/s]",
    "omega_r [rad/s]",
    "phi_l [rad]",
    "phi_r [rad]",
    "dphi_l [rad/s]",
    "dphi_r [rad/s]",
    "vx_c [m/s]",
    "vy_c [m/s]",
    "omega_c [rad/s]",
    "x_o [m]",
    "y_o [m]",
)
"""Meaning and unit of each entry of ``observation["observation"]``."""

_ZERO4 = (0.0, 0.0, 0.0, 0.0)


class DASMRGoalEnv(gym.Env[dict[str, np.ndarray], np.ndarray]):
    """Drive a double-Ackermann robot (the RR100) to a goal position past an obstacle.

    The task of Deflesselle et al., "Towards Safe Maneuvering of Double-Ackermann-Steering Robots
    with a Soft Actor-Critic Framework": a 100 kg four-wheel-steering rover starts at the centre
    of an 8 m square workspace and must bring its centre within d_th = 0.15 m of a goal (any
    heading) without coming within 0.05 m of a fixed obstacle. It cannot turn on the spot.

    **Action space**: ``Box(-1, 1, (2,), float32)``, a = (v, omega_c) normalised. It is scaled by
    v_max = wheel limit x wheel radius (0.66 m/s) and omega_max = v_max / R_min (0.93 rad/s), then
    saturated to the nearest command the robot can drive (see :func:`dasmr.robot.saturate`:
    |omega_c| <= |v| / R_min, wheel spins within their limit), turned into four steering angles
    and four wheel spins by the double-Ackermann kinematics, and ramped by the actuator rate
    limits. Out-of-range actions are clipped; NaN or infinite ones raise ``ValueError``.

    **Observation space**: a ``Dict`` of float32 ``Box`` es.

    ``observation`` (16,), the paper's state, in the paper's order:

    =====  =========================================================  ======
    index  meaning                                                    unit
    =====  =========================================================  ======
    0-1    X_c: robot centre (x, y)                                   m
    2-3    X_d: goal (x, y)                                           m
    4      theta_c: heading, counter-clockwise from +x, in (-pi, pi]  rad
    5-6    omega_l, omega_r: front-left / front-right wheel spin,     rad/s
           positive rolling forward
    7-8    phi_l, phi_r: front-left / front-right steering angle,     rad
           positive counter-clockwise (rear wheels mirror them)
    9-10   dphi_l, dphi_r: their rates                                rad/s
    11-12  V_c: centre velocity (x, y) in the world frame             m/s
    13     omega_c: yaw rate                                          rad/s
    14-15  X_o: obstacle centre (x, y)                                m
    =====  =========================================================  ======

    ``achieved_goal`` (2,): the centre (x, y) [m]. ``desired_goal`` (2,): the goal (x, y) [m].

    **Rewards** (:mod:`dasmr.envs.reward`): sparse, eq. (5) of the paper: -100 when the centre
    is outside the workspace, else -10 when the robot is closer than 0.05 m to the obstacle,
    else +1 within d_th of the goal, else -1. ``compute_reward`` recomputes it from
    ``achieved_goal``, ``desired_goal`` and the ``collision`` / ``out_of_bounds`` flags of
    ``info``: HER relabelling keeps the safety penalties only if the replay buffer stores the
    infos (SB3's ``HerReplayBuffer(copy_info_dict=True)``). ``reward_type="dense"`` gives the
    baseline's -distance plus the same penalties.

    **Starting state**: centre at (0, 0) heading +x, wheels straight and still. The goal is drawn
    from the env's seeded generator uniformly in x in [-2, 2], y in [0.8, 2] m, redrawn while it
    is closer than ``EnvConfig.goal_exclusion_radius_m`` (0.425 m) to the obstacle centre, where
    no collision-free pose can reach it. ``reset(options={"goal": (x, y)})`` sets the goal.

    **Episode end**: reaching the goal terminates the episode (``terminate_on_success``; off: the
    robot drives on). Leaving the workspace truncates it, as in the paper, and so does the step
    limit (800 steps at 40 Hz = 20 s); neither is ever ``terminated``, so value targets bootstrap
    through them. HER relabels transitions with their stored done flags: a transition that ended
    an episode by reaching the original goal stays terminal under any relabelled goal.

    **Info**: ``is_success`` (goal reached with no collision and never outside the workspace so
    far), ``goal_reached``, ``collision`` (this step), ``out_of_bounds``, ``distance`` [m],
    ``obstacle_distance`` [m] (PyBullet closest points, read up to ``clearance_range_m``),
    ``path_length`` [m] driven so far, ``steering`` (the four measured steering angles [rad],
    front-left, front-right, rear-left, rear-right), each reward term as ``reward_<name>``, and the command
    actually applied after saturation (``command_v`` [m/s], ``command_omega`` [rad/s],
    ``steering_limited``, ``wheel_limited``).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array", "human"], "render_fps": 40}

    def __init__(
        self,
        config: EnvConfig | None = None,
        render_mode: str | None = None,
        render_size_px: int = 480,
    ) -> None:
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}"
            )
        self.config = config if config is not None else EnvConfig()
        self.render_mode = render_mode
        self._render_size_px = render_size_px
        robot = self.config.robot
        scene = self.config.scene
        self._v_scale = robot.max_speed_m_s
        self._omega_scale = robot.max_yaw_rate_rad_s
        dt = scene.control_dt_s
        self._max_steering_change = robot.steering_command_rate_rad_s * dt
        self._max_spin_change = robot.wheel_acceleration_rad_s2 * dt
        self._obstacle_xy = tuple(float(c) for c in scene.obstacle_xy_m)
        self._world = World(robot, scene, self.config.distance_threshold_m, gui=render_mode == "human")

        self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        half = scene.half_size_m
        goal_box = spaces.Box(-2.0 * half, 2.0 * half, shape=(2,), dtype=np.float32)
        self.observation_space = spaces.Dict(
            {
                "observation": spaces.Box(-np.inf, np.inf, shape=(16,), dtype=np.float32),
                "achieved_goal": goal_box,
                "desired_goal": goal_box,
            }
        )
        self._goal: tuple[float, float] | None = None
        self._last_step_time = 0.0
        self._start_episode((0.0, 0.0))

    def _start_episode(self, xy: tuple[float, float]) -> None:
        """Per-episode bookkeeping back to its start: ramps at rest, counters and flags cleared."""
        self._steering_cmd = _ZERO4
        self._spin_cmd = _ZERO4
        self._steps = 0
        self._path_length = 0.0
        self._collided = False
        self._left_workspace = False
        self._last_xy = xy

    # -- Gymnasium API ----------------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """Start an episode: robot at the start pose, a new goal (or ``options["goal"]``)."""
        super().reset(seed=seed)
        if options and options.get("goal") is not None:
            self._goal = validate_goal(self.config, options["goal"])
        else:
            self._goal = sample_goal(self.config, self.np_random)
        self._world.reset()
        self._world.set_goal_marker(self._goal)
        state = self._world.state()
        self._start_episode((state.x_m, state.y_m))
        obs = self._observe(state)
        distance = self._distance(obs)
        collision = state.obstacle_distance_m < self.config.collision_margin_m
        reached = bool(goal_reached(distance, self.config.distance_threshold_m))
        info = self._info(state, distance, reached, collision, False, {}, None)
        return obs, info

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Act, simulate one 40 Hz control step, observe, score, decide the episode's end."""
        if self._goal is None:
            raise RuntimeError("DASMRGoalEnv.step() called before reset(): call reset() first")
        # 1. act
        command = self._act(action)
        # 2. simulate
        self._world.step()
        # 3. observe
        state = self._world.state()
        obs = self._observe(state)
        self._steps += 1
        self._path_length += math.hypot(state.x_m - self._last_xy[0], state.y_m - self._last_xy[1])
        self._last_xy = (state.x_m, state.y_m)
        # 4. reward terms
        distance = self._distance(obs)
        collision = state.obstacle_distance_m < self.config.collision_margin_m
        out_of_bounds = not self.config.scene.in_workspace(state.x_m, state.y_m)
        self._collided |= collision
        self._left_workspace |= out_of_bounds
        terms = reward_module.reward_terms(self.config, distance, collision, out_of_bounds)
        reward = float(sum(terms.values()))
        # 5. terminated
        reached = bool(goal_reached(distance, self.config.distance_threshold_m))
        terminated = self.config.terminate_on_success and reached
        # 6. truncated
        truncated = out_of_bounds or self._steps >= self.config.max_episode_steps
        # 7. info
        info = self._info(state, distance, reached, collision, out_of_bounds, terms, command)
        if self.render_mode == "human":
            self._hold_real_time()
        return obs, reward, terminated, truncated, info

    def compute_reward(self, achieved_goal: np.ndarray, desired_goal: np.ndarray, info: Any) -> np.ndarray:
        """Pure, batched reward (see :func:`dasmr.envs.reward.compute_reward`)."""
        return reward_module.compute_reward(self.config, achieved_goal, desired_goal, info)

    def render(self) -> np.ndarray | None:
        """``rgb_array``: a top-down image of the workspace. ``human``: the GUI shows it live."""
        if self.render_mode == "rgb_array":
            return self._world.render(self._render_size_px, self._render_size_px)
        return None

    def close(self) -> None:
        """Release the physics client."""
        self._world.close()

    # -- parts of step ----------------------------------------------------------------------
    def _act(self, action: np.ndarray) -> SaturatedCommand:
        if np.shape(action) != (2,):
            raise ValueError(f"action must have shape (2,), got {np.shape(action)}")
        a0, a1 = float(action[0]), float(action[1])
        if not (math.isfinite(a0) and math.isfinite(a1)):
            raise ValueError(f"action {[a0, a1]} contains NaN or infinity")
        v = self._v_scale * min(1.0, max(-1.0, a0))
        omega = self._omega_scale * min(1.0, max(-1.0, a1))
        command, wheels = wheel_commands(self.config.robot, v, omega)
        self._steering_cmd = slew(self._steering_cmd, wheels.steering_rad, self._max_steering_change)
        self._spin_cmd = slew(self._spin_cmd, wheels.spin_rad_s, self._max_spin_change)
        self._world.command(self._steering_cmd, self._spin_cmd)
        return command

    def _observe(self, state: RobotState) -> dict[str, np.ndarray]:
        assert self._goal is not None
        yaw = state.yaw_rad
        observation = np.array(
            (
                state.x_m,
                state.y_m,
                self._goal[0],
                self._goal[1],
                yaw,
                state.spin_rad_s[0],
                state.spin_rad_s[1],
                state.steering_rad[0],
                state.steering_rad[1],
                state.steering_rate_rad_s[0],
                state.steering_rate_rad_s[1],
                state.vx_m_s,
                state.vy_m_s,
                state.yaw_rate_rad_s,
                self._obstacle_xy[0],
                self._obstacle_xy[1],
            ),
            dtype=np.float32,
        )
        return {
            "observation": observation,
            "achieved_goal": observation[0:2].copy(),
            "desired_goal": observation[2:4].copy(),
        }

    @staticmethod
    def _distance(obs: dict[str, np.ndarray]) -> float:
        # From the float32 goals with the operations of reward.goal_distance, so that the step
        # reward equals compute_reward bit for bit.
        o = obs["observation"]
        dx = float(o[0]) - float(o[2])
        dy = float(o[1]) - float(o[3])
        return math.sqrt(dx * dx + dy * dy)

    def _info(
        self,
        state: RobotState,
        distance: float,
        reached: bool,
        collision: bool,
        out_of_bounds: bool,
        terms: dict[str, float],
        command: SaturatedCommand | None,
    ) -> dict[str, Any]:
        info: dict[str, Any] = {
            "is_success": is_success(reached, self._collided, self._left_workspace),
            "goal_reached": reached,
            "collision": bool(collision),
            "out_of_bounds": bool(out_of_bounds),
            "distance": distance,
            "obstacle_distance": state.obstacle_distance_m,
            "path_length": self._path_length,
            "steering": state.steering_rad,
        }
        for name, value in terms.items():
            info[f"reward_{name}"] = float(value)
        if command is not None:
            info["command_v"] = command.v_m_s
            info["command_omega"] = command.omega_rad_s
            info["steering_limited"] = command.steering_limited
            info["wheel_limited"] = command.wheel_limited
        return info

    def _hold_real_time(self) -> None:
        period = self.config.scene.control_dt_s
        wait = self._last_step_time + period - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
        self._last_step_time = time.perf_counter()

    # -- read-only views for tools (planner, rendering) -------------------------------------
    @property
    def goal(self) -> tuple[float, float] | None:
        """The current episode's goal (x, y) [m], or None before the first reset."""
        return self._goal

    @property
    def world(self) -> World:
        """The PyBullet world (for inspection; stepping it directly bypasses the env)."""
        return self._world
