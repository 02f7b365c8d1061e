"""Robot descriptions (URDF, xacro, MJCF) generated from sloshlab's robot data.

Nothing here is typed in by hand: the kinematic chain comes from the robot's DH table and
joint mapping (:class:`sloshlab.robots.RobotModel`), the limits from its limit tables, the
tool from a :class:`sloshlab.robots.Tool`, and the support from a
:class:`~sloshlab.simulation.support.ContainerSupport`. So the descriptions cannot drift
from the kinematics used to plan and to solve trajectories.

The chain (the ROS-Industrial layout)::

    base_link -joint_1-> link_1 -...-> link_6 -fixed-> flange -tool-> tcp
    tcp -fixed-> container          (wall, liquid)
    tcp -fixed-> support            (tray, column, flange plate, camera arms)
    support -fixed-> <camera>_link -fixed-> <camera>_optical_frame

How the chain reproduces the controller convention: at the controller zero (q = 0) every
``link_i`` frame is parallel to ``base_link`` and sits on joint i's axis, at the origin of
DH frame i-1. The axis of joint i is ``dh_sign[i] * z_{i-1}`` evaluated at q = 0, so a
positive controller angle turns the joint the way the controller does
(``theta_DH = dh_sign * q + dh_offset``). The fixed ``flange`` joint carries the
orientation of DH frame 6 at q = 0, so the URDF's ``flange`` equals ``robot.fk(q)`` for
every q (this is the product-of-exponentials form of the same chain).

Geometry is made of primitives (cylinders, boxes, spheres), no meshes. Link masses are
those of the primitives at an effective density of 2000 kg/m^3 (hollow cast links), with
their exact primitive inertias; they are plausible, not identified.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

from sloshlab.errors import ConfigError
from sloshlab.frames import rpy_from_matrix
from sloshlab.robots import RobotModel, Tool, get_robot
from sloshlab.robots.tool import tool_matrix
from sloshlab.simulation.mjcf import mjcf_from_description
from sloshlab.simulation.support import DEFAULT_SUPPORT, ContainerSupport
from sloshlab.simulation.urdf import urdf_from_description

__all__ = [
    "DEFAULT_TOOL",
    "Geom",
    "Inertial",
    "Joint",
    "Link",
    "RobotDescription",
    "build_description",
    "rpy_from_matrix",  # re-exported from sloshlab.frames
]

#: The lab's container tool: TCP 80 mm along the flange z axis (thesis eq. 3.1).
DEFAULT_TOOL = get_robot("smartsix").default_tool  # the lab's 0.08 m tool (robot data)
#: Effective density of the arm's primitive links [kg/m^3].
LINK_DENSITY = 2000.0
#: Density of the printed support [kg/m^3], only used to share its mass among its parts.
_SUPPORT_DENSITY = 1.0

GeomKind = Literal["cylinder", "box", "sphere"]

# Colours (rgba): Comau-like orange links, dark grey joints and base.
_ORANGE = (0.93, 0.45, 0.10, 1.0)
_GREY = (0.25, 0.25, 0.27, 1.0)
_LIGHT = (0.80, 0.80, 0.82, 1.0)
_SUPPORT = (0.15, 0.55, 0.35, 1.0)
_CAMERA = (0.05, 0.05, 0.05, 1.0)
_GLASS = (0.85, 0.90, 1.0, 0.25)
_WATER = (0.05, 0.25, 0.95, 1.0)

#: Reflected rotor inertia per joint [kg m^2] at a reference arm length of 0.59 m
#: (Smart SiX upper arm); scaled with (a2 / 0.59)^3 for other arms. An estimate: typical
#: industrial servo rotors (1e-4 to 5e-4 kg m^2) behind gear ratios of 100 to 150.
_ARMATURE_REF = np.array([3.0, 3.0, 1.5, 0.3, 0.3, 0.15])
#: Peak joint torques [N m]: Racer-5 values of Comau's official description (BSD-2);
#: for other arms scaled with (a2 / 0.37)^4 (mass ~ length^3 times lever ~ length).
_EFFORT_RACER5 = np.array([216.0, 178.0, 82.0, 34.0, 23.0, 18.0])


@dataclass(frozen=True, slots=True)
class Geom:
    """A primitive shape fixed to a link.

    Attributes
    ----------
    kind : {"cylinder", "box", "sphere"}
        Shape; a cylinder's axis is the local z axis.
    pose : ndarray, shape (4, 4)
        Pose of the shape in the link frame [m].
    size : tuple of float
        Cylinder ``(radius, length)``, box full edge lengths ``(x, y, z)``, sphere
        ``(radius,)`` [m].
    rgba : tuple of float
        Colour and opacity.
    collision : bool
        Whether the shape is also a collision shape.
    name : str
        Name (unique within the link).
    mass : float or None
        Mass [kg]; None to take it from the link density.
    """

    kind: GeomKind
    pose: NDArray[np.float64]
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    collision: bool = True
    name: str = ""
    mass: float | None = None

    @property
    def volume(self) -> float:
        """Volume of the shape [m^3]."""
        if self.kind == "cylinder":
            return math.pi * self.size[0] ** 2 * self.size[1]
        if self.kind == "box":
            return float(np.prod(self.size))
        return 4.0 / 3.0 * math.pi * self.size[0] ** 3

    def inertia_about_centre(self, mass: float) -> NDArray[np.float64]:
        """Inertia tensor of a solid shape of this mass about its centre, shape frame."""
        if self.kind == "cylinder":
            r, h = self.size
            ixx = mass * (3 * r * r + h * h) / 12.0
            return np.diag([ixx, ixx, 0.5 * mass * r * r])
        if self.kind == "box":
            x, y, z = self.size
            return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])
        r = self.size[0]
        return np.eye(3) * 0.4 * mass * r * r


@dataclass(frozen=True, slots=True)
class Inertial:
    """Mass properties of a link.

    Attributes
    ----------
    mass : float
        [kg].
    com : ndarray, shape (3,)
        Centre of mass in the link frame [m].
    inertia : ndarray, shape (3, 3)
        Inertia tensor about the centre of mass, link axes [kg m^2].
    """

    mass: float
    com: NDArray[np.float64]
    inertia: NDArray[np.float64]


@dataclass(frozen=True, slots=True)
class Link:
    """A rigid body of the description: name, shapes and mass properties."""

    name: str
    geoms: tuple[Geom, ...] = ()
    inertial: Inertial | None = None


@dataclass(frozen=True, slots=True)
class Joint:
    """A joint between two links.

    Attributes
    ----------
    name : str
    type : {"revolute", "fixed"}
    parent, child : str
        Link names.
    origin : ndarray, shape (4, 4)
        Pose of the child frame in the parent frame at q = 0 [m].
    axis : ndarray, shape (3,) or None
        Rotation axis in the child (= joint) frame, unit vector; None when fixed.
    lower, upper : float
        Position limits [rad] (revolute only).
    velocity : float
        Speed limit [rad/s].
    effort : float
        Torque limit [N m] (an estimate, see the module notes).
    """

    name: str
    type: Literal["revolute", "fixed"]
    parent: str
    child: str
    origin: NDArray[np.float64]
    axis: NDArray[np.float64] | None = None
    lower: float = 0.0
    upper: float = 0.0
    velocity: float = 0.0
    effort: float = 0.0


def _transform(p: npt.ArrayLike, R: npt.ArrayLike | None = None) -> NDArray[np.float64]:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


def _rot_z_to(direction: NDArray[np.float64]) -> NDArray[np.float64]:
    """Return a rotation whose z axis is ``direction`` (unit)."""
    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _cylinder_between(
    p0: npt.ArrayLike,
    p1: npt.ArrayLike,
    radius: float,
    rgba: tuple[float, float, float, float],
    name: str,
    *,
    collision: bool = True,
) -> Geom:
    a, b = np.asarray(p0, dtype=np.float64), np.asarray(p1, dtype=np.float64)
    d = b - a
    length = float(np.linalg.norm(d))
    return Geom(
        "cylinder",
        _transform((a + b) / 2.0, _rot_z_to(d)),
        (radius, length),
        rgba,
        collision,
        name,
    )


def _cylinder_along(
    centre: npt.ArrayLike,
    axis: npt.ArrayLike,
    radius: float,
    length: float,
    rgba: tuple[float, float, float, float],
    name: str,
    *,
    collision: bool = True,
) -> Geom:
    return Geom(
        "cylinder",
        _transform(centre, _rot_z_to(np.asarray(axis, dtype=np.float64))),
        (radius, length),
        rgba,
        collision,
        name,
    )


def _inertial(
    geoms: tuple[Geom, ...], density: float, *, total_mass: float | None = None
) -> Inertial | None:
    parts = [g for g in geoms if g.volume > 0]
    if not parts:
        return None
    masses = np.array(
        [g.mass if g.mass is not None else density * g.volume for g in parts]
    )
    if total_mass is not None:
        free = np.array([g.mass is None for g in parts])
        fixed_mass = masses[~free].sum()
        if free.any():
            masses[free] *= max(total_mass - fixed_mass, 0.0) / masses[free].sum()
    m = float(masses.sum())
    centres = np.array([g.pose[:3, 3] for g in parts])
    com = (masses[:, None] * centres).sum(axis=0) / m
    inertia = np.zeros((3, 3))
    for g, mi, c in zip(parts, masses, centres, strict=True):
        R = g.pose[:3, :3]
        r = c - com
        inertia += R @ g.inertia_about_centre(float(mi)) @ R.T + mi * (
            np.dot(r, r) * np.eye(3) - np.outer(r, r)
        )
    return Inertial(m, com, inertia)


def _dh_frames_at_zero(robot: RobotModel) -> NDArray[np.float64]:
    """DH frames 0..6 at the controller zero, shape (7, 4, 4), in the base frame."""
    frames = [np.eye(4)]
    theta = robot.dh_sign * 0.0 + robot.dh_offset
    for i in range(6):
        ct, st = math.cos(theta[i]), math.sin(theta[i])
        ca, sa = math.cos(robot.dh_alpha[i]), math.sin(robot.dh_alpha[i])
        A = np.array(
            [
                [ct, -st * ca, st * sa, robot.dh_a[i] * ct],
                [st, ct * ca, -ct * sa, robot.dh_a[i] * st],
                [0.0, sa, ca, robot.dh_d[i]],
                [0.0, 0.0, 0.0, 1.0],
            ]
        )
        frames.append(frames[-1] @ A)
    return np.array(frames)


def _snap_axis(v: NDArray[np.float64]) -> NDArray[np.float64]:
    v = np.where(np.abs(v) < 1e-12, 0.0, v)
    v = np.where(np.abs(np.abs(v) - 1.0) < 1e-12, np.sign(v), v)
    return v / np.linalg.norm(v) + 0.0


@dataclass(frozen=True)
class RobotDescription:
    """A robot with its tool and support as links and joints, ready to export.

    Build it with :func:`build_description`. Export with :meth:`to_urdf`,
    :meth:`to_xacro` or :meth:`to_mjcf`; :meth:`link_poses` is the chain's own FK.

    Attributes
    ----------
    robot : RobotModel
    tool : ndarray, shape (4, 4)
        ``flange2tcp`` [m].
    support : ContainerSupport or None
    links : tuple of Link
    joints : tuple of Joint
        In tree order (a parent always comes before its children).
    armature : ndarray, shape (6,)
        Reflected rotor inertia per joint [kg m^2] (simulation only).
    """

    robot: RobotModel
    tool: NDArray[np.float64]
    support: ContainerSupport | None
    links: tuple[Link, ...]
    joints: tuple[Joint, ...]
    armature: NDArray[np.float64] = field(repr=False)

    @property
    def name(self) -> str:
        """Robot name used in the XML (``comau_smartsix`` / ``comau_racer5``)."""
        return f"comau_{self.robot.name}"

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The six arm joint names, in controller order."""
        return tuple(self.robot.joint_names)

    def link(self, name: str) -> Link:
        """Return the link called ``name``."""
        for lk in self.links:
            if lk.name == name:
                return lk
        msg = f"no link {name!r} in {self.name}; links are {[lk.name for lk in self.links]}"
        raise ConfigError(msg)

    # ------------------------------------------------------------------ kinematics
    def link_poses(self, q: npt.ArrayLike) -> dict[str, NDArray[np.float64]]:
        """Pose of every link frame in ``base_link`` for joints ``q`` (..., 6).

        Returns
        -------
        dict of str to ndarray, shape (..., 4, 4)
        """
        from sloshlab._validation import check_joints

        qa = check_joints(q)
        batch = qa.shape[:-1]
        poses: dict[str, NDArray[np.float64]] = {
            "base_link": np.broadcast_to(np.eye(4), (*batch, 4, 4))
        }
        index = {n: i for i, n in enumerate(self.joint_names)}
        for j in self.joints:
            T = poses[j.parent] @ j.origin
            if j.type == "revolute":
                assert j.axis is not None
                T = T @ _axis_angle_transforms(j.axis, qa[..., index[j.name]])
            poses[j.child] = T
        return poses

    # ------------------------------------------------------------------ export
    def to_urdf(self) -> str:
        """Return the description as a URDF document (a string)."""
        return urdf_from_description(self)

    def to_xacro(self) -> str:
        """Return the description as a xacro file with the tool (and the support) as arguments.

        Arguments: ``tool_x tool_y tool_z`` [m], ``tool_roll tool_pitch tool_yaw`` [rad]
        (defaults: this description's tool) and ``with_support`` (default true). Run
        ``xacro comau_smartsix.urdf.xacro tool_z:=0.106`` to get the URDF.
        """
        return urdf_from_description(self, xacro=True)

    def to_mjcf(
        self,
        *,
        timestep: float = 0.002,
        kp: npt.ArrayLike | None = None,
        kv: npt.ArrayLike | None = None,
        floor: bool = True,
        exclude: Sequence[tuple[str, str]] = (),
    ) -> str:
        """Return the description as a MuJoCo MJCF model with position servos (a string).

        See :func:`sloshlab.simulation.mjcf.mjcf_from_description` for the parameters
        and the modelling choices; ``exclude`` pairs typically come from
        :func:`sloshlab.simulation.physics.spurious_contact_pairs`.
        """
        return mjcf_from_description(
            self, timestep=timestep, kp=kp, kv=kv, floor=floor, exclude=exclude
        )

    def support_links(self) -> set[str]:
        """Names of the links fixed below the TCP (container, support, cameras)."""
        names = {"tcp"}
        for j in self.joints:
            if j.parent in names:
                names.add(j.child)
        return names - {"tcp"}

    def joint_space_inertia(self, q: npt.ArrayLike) -> NDArray[np.float64]:
        """Diagonal of the joint-space inertia matrix at ``q`` (6,) [kg m^2].

        ``M_ii`` is the inertia of everything beyond joint i about joint i's axis with
        the other joints locked, plus the armature; computed from the links' mass
        properties with this description's own FK.
        """
        poses = self.link_poses(q)
        out = np.array(self.armature, dtype=np.float64)
        by_child = {j.child: j for j in self.joints}
        for i, n in enumerate(self.joint_names):
            joint = next(j for j in self.joints if j.name == n)
            Tj = poses[joint.child]
            assert joint.axis is not None
            axis = Tj[:3, :3] @ joint.axis
            point = Tj[:3, 3]
            # Links downstream of this joint.
            down = {joint.child}
            changed = True
            while changed:
                changed = False
                for c, jj in by_child.items():
                    if jj.parent in down and c not in down:
                        down.add(c)
                        changed = True
            for lk in self.links:
                if lk.name not in down or lk.inertial is None:
                    continue
                T = poses[lk.name]
                com = T[:3, :3] @ lk.inertial.com + T[:3, 3]
                r = com - point
                r_perp = r - np.dot(r, axis) * axis
                Iw = T[:3, :3] @ lk.inertial.inertia @ T[:3, :3].T
                out[i] += lk.inertial.mass * float(np.dot(r_perp, r_perp)) + float(
                    axis @ Iw @ axis
                )
        return out

    def servo_gains(
        self, *, bandwidth: float = 2 * math.pi * 12.0, damping_ratio: float = 1.0
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Servo gains ``kp = I w^2``, ``kv = 2 zeta I w`` per joint.

        ``I`` is the largest joint-space inertia over the robot's named start
        configurations and its zero, so the servo keeps at least ``bandwidth`` [rad/s]
        where the arm is stretched and stays stable at 2 ms steps where it is folded.
        """
        qs = [np.zeros(6), *self.robot.start_configurations.values()]
        inertia = np.max([self.joint_space_inertia(q) for q in qs], axis=0)
        kp = inertia * bandwidth**2
        kv = 2.0 * damping_ratio * inertia * bandwidth
        return kp, kv


def _axis_angle_transforms(
    axis: NDArray[np.float64], angle: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Rotation about a unit axis by angles (...) as transforms (..., 4, 4)."""
    a = np.asarray(angle, dtype=np.float64)
    R = (
        Rotation.from_rotvec(a.reshape(-1, 1) * axis)
        .as_matrix()
        .reshape(*a.shape, 3, 3)
    )
    T = np.zeros((*a.shape, 4, 4))
    T[..., :3, :3] = R
    T[..., 3, 3] = 1.0
    return T


def build_description(
    robot: RobotModel | str,
    *,
    tool: Tool | npt.ArrayLike | None = None,
    support: ContainerSupport | None = DEFAULT_SUPPORT,
) -> RobotDescription:
    """Build the description of an arm with its tool and (optionally) the support.

    Parameters
    ----------
    robot : RobotModel or str
        The arm, or its name (``"smartsix"``, ``"racer5"``).
    tool : Tool or array-like, shape (4, 4), optional
        ``flange2tcp``; default the lab's container TCP (80 mm along flange z).
    support : ContainerSupport or None, optional
        The container support; None for the bare arm with its tool frame.

    Returns
    -------
    RobotDescription

    Examples
    --------
    >>> desc = build_description("smartsix")
    >>> [j.name for j in desc.joints][:7]
    ['joint_1', 'joint_2', 'joint_3', 'joint_4', 'joint_5', 'joint_6', 'flange_joint']
    >>> desc.joints[0].axis.tolist()  # the Comau axis 1 turns clockwise seen from above
    [0.0, 0.0, -1.0]
    """
    rb = get_robot(robot) if isinstance(robot, str) else robot
    T_tool = tool_matrix(tool if tool is not None else DEFAULT_TOOL)
    assert T_tool is not None
    F = _dh_frames_at_zero(rb)
    scale = float(rb.dh_a[1]) if rb.dh_a[1] > 0.1 else float(rb.opw.c2)
    r_arm, r_wrist, r_base = 0.11 * scale, 0.07 * scale, 0.33 * scale
    radii = [r_arm, r_arm, r_arm, r_wrist, r_wrist, 0.6 * r_wrist]
    points = [
        F[i][:3, 3] for i in range(7)
    ]  # joint i+1 sits at the origin of DH frame i
    links: list[Link] = []
    joints: list[Joint] = []

    base_geoms = (
        Geom(
            "cylinder",
            _transform((0.0, 0.0, 0.125 * rb.dh_d[0])),
            (r_base, 0.25 * rb.dh_d[0]),
            _GREY,
            True,
            "pedestal",
        ),
    )
    links.append(Link("base_link", base_geoms, _inertial(base_geoms, LINK_DENSITY)))
    effort = _EFFORT_RACER5 * (scale / 0.37) ** 4
    armature = _ARMATURE_REF * (scale / 0.59) ** 3
    for i in range(6):
        p_i = points[i]
        z_prev = F[i][:3, 2]
        axis = _snap_axis(rb.dh_sign[i] * z_prev)
        origin = _transform(p_i - (points[i - 1] if i > 0 else np.zeros(3)))
        # Geometry of DH link i+1 at q = 0, in the link frame (origin p_i, base-aligned).
        A = np.zeros(3)
        B = A + rb.dh_d[i] * z_prev
        C = points[i + 1] - p_i
        r = radii[i]
        geoms = [_cylinder_along(A, axis, 1.15 * r, 2.3 * r, _GREY, "motor")]
        if i == 0:
            geoms = [
                _cylinder_along(
                    A + 0.3 * (B - A),
                    axis,
                    1.2 * r_arm,
                    0.4 * rb.dh_d[0],
                    _GREY,
                    "turret",
                )
            ]
        if np.linalg.norm(B - A) > 1e-6:
            # link_1 starts on top of the pedestal (it cannot touch the floor)
            A0 = A + 0.25 * (B - A) if i == 0 else A
            geoms.append(_cylinder_between(A0, B, r, _ORANGE, "segment_d"))
        if np.linalg.norm(C - B) > 1e-6:
            geoms.append(_cylinder_between(B, C, r, _ORANGE, "segment_a"))
        if i == 5:
            geoms.append(
                _cylinder_along(C, axis, 1.4 * r, 0.01, _LIGHT, "flange_plate")
            )
        gt = tuple(geoms)
        links.append(Link(f"link_{i + 1}", gt, _inertial(gt, LINK_DENSITY)))
        joints.append(
            Joint(
                rb.joint_names[i],
                "revolute",
                "base_link" if i == 0 else f"link_{i}",
                f"link_{i + 1}",
                origin,
                axis,
                float(rb.joint_limits[i, 0]),
                float(rb.joint_limits[i, 1]),
                float(rb.velocity_limits[i]),
                float(effort[i]),
            )
        )
    # Flange = DH frame 6: offset from link_6's origin, orientation of F6 at zero.
    flange_origin = _transform(points[6] - points[5], F[6][:3, :3])
    links.append(Link("flange"))
    joints.append(Joint("flange_joint", "fixed", "link_6", "flange", flange_origin))
    links.append(Link("tcp"))
    joints.append(Joint("tool_joint", "fixed", "flange", "tcp", np.array(T_tool)))
    if support is not None:
        links.extend(_support_links(support, T_tool))
        joints.append(Joint("container_joint", "fixed", "tcp", "container", np.eye(4)))
        joints.append(Joint("support_joint", "fixed", "tcp", "support", np.eye(4)))
        for cam in support.cameras:
            cam2tcp = cam.cam2tcp()
            # <camera>_link: ROS body frame (x forward, z up); optical frame: OpenCV.
            body_R = cam2tcp[:3, :3] @ np.array(
                [[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]]
            )
            link_T = _transform(cam2tcp[:3, 3], body_R)
            joints.append(
                Joint(
                    f"{cam.name}_joint", "fixed", "support", f"{cam.name}_link", link_T
                )
            )
            optical = np.linalg.inv(link_T) @ cam2tcp
            joints.append(
                Joint(
                    f"{cam.name}_optical_joint",
                    "fixed",
                    f"{cam.name}_link",
                    f"{cam.name}_optical_frame",
                    optical,
                )
            )
    return RobotDescription(
        rb, np.array(T_tool), support, tuple(links), tuple(joints), armature
    )


def _support_links(s: ContainerSupport, T_tool: NDArray[np.float64]) -> list[Link]:
    R, t = s.container_radius, s.tray_thickness
    wall_r = R + s.wall_thickness
    # the column joins the tray's underside to the flange: for a container off the flange
    # axis (a tray's outer cup) a column straight down the container axis ran beside the
    # wrist and into link 4 (issue 13's verify on c1/c2 of the lab's tray)
    flange_in_tcp = -T_tool[:3, :3].T @ T_tool[:3, 3]
    column_top = np.array([0.0, 0.0, -t])
    column_vec = flange_in_tcp - column_top
    column_len = float(np.linalg.norm(column_vec))
    if column_len < 0.002:  # a flange at the tray: a stub along the axis
        column_vec, column_len = np.array([0.0, 0.0, -0.002]), 0.002
    container_geoms = (
        Geom(
            "cylinder",
            _transform((0, 0, s.container_height / 2)),
            (wall_r, s.container_height),
            _GLASS,
            True,
            "wall",
            s.container_mass,
        ),
        Geom(
            "cylinder",
            _transform((0, 0, s.fill_height / 2)),
            (R, s.fill_height),
            _WATER,
            False,
            "liquid",
            s.liquid_mass,
        ),
    )
    support_geoms: list[Geom] = [
        Geom(
            "cylinder",
            _transform((0, 0, -t / 2)),
            (wall_r + 0.012, t),
            _SUPPORT,
            True,
            "tray",
        ),
        Geom(
            "cylinder",
            _transform(column_top + column_vec / 2, _rot_z_to(column_vec)),
            (s.column_radius, column_len),
            _SUPPORT,
            True,
            "column",
        ),
    ]
    cams = []
    for cam in s.cameras:
        ca, sa = math.cos(cam.azimuth), math.sin(cam.azimuth)
        r0, r1 = wall_r + 0.008, cam.distance + 0.02
        support_geoms.append(
            Geom(
                "box",
                _transform(
                    ((r0 + r1) / 2 * ca, (r0 + r1) / 2 * sa, -t / 2),
                    np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1.0]]),
                ),
                (r1 - r0, 0.02, t),
                _SUPPORT,
                True,
                f"arm_{cam.name}",
            )
        )
        support_geoms.append(
            Geom(
                "box",
                _transform((r1 * ca, r1 * sa, (cam.height - 0.03) / 2)),
                (0.012, 0.012, cam.height - 0.03 + t),
                _SUPPORT,
                True,
                f"post_{cam.name}",
            )
        )
        # GoPro Hero 8 body, about 66 x 49 x 28 mm, behind the optical centre.
        cam_geoms = (
            Geom(
                "box",
                _transform((-0.016, 0.0, 0.0)),
                (0.028, 0.066, 0.049),
                _CAMERA,
                True,
                "body",
                s.camera_mass,
            ),
            Geom(
                "cylinder",
                _transform(
                    (0.0, 0.0, 0.0), np.array([[0, 0, 1.0], [0, 1, 0], [-1, 0, 0]])
                ),
                (0.011, 0.006),
                _GREY,
                False,
                "lens",
                1e-3,
            ),
        )
        cams.append(Link(f"{cam.name}_link", cam_geoms, _inertial(cam_geoms, 1.0)))
        cams.append(Link(f"{cam.name}_optical_frame"))
    sg = tuple(support_geoms)
    return [
        Link("container", container_geoms, _inertial(container_geoms, 1.0)),
        Link("support", sg, _inertial(sg, _SUPPORT_DENSITY, total_mass=s.support_mass)),
        *cams,
    ]
