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
from xml.sax.saxutils import escape

import numpy as np
import numpy.typing as npt
from numpy.typing import NDArray

from sloshlab.errors import ConfigError
from sloshlab.frames import quat_from_matrix, quat_wxyz_from_xyzw
from sloshlab.robots import RobotModel, Tool, get_robot
from sloshlab.robots.tool import tool_matrix
from sloshlab.simulation.support import DEFAULT_SUPPORT, ContainerSupport

__all__ = [
    "DEFAULT_TOOL",
    "Geom",
    "Inertial",
    "Joint",
    "Link",
    "RobotDescription",
    "build_description",
    "rpy_from_matrix",
]

#: The lab's container tool: TCP 80 mm along the flange z axis (thesis eq. 3.1).
DEFAULT_TOOL = Tool.from_offset((0.0, 0.0, 0.08))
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


def rpy_from_matrix(R: npt.ArrayLike) -> NDArray[np.float64]:
    """URDF roll-pitch-yaw [rad] of a rotation, ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``.

    Examples
    --------
    >>> from sloshlab.frames import rot_x, rot_y, rot_z
    >>> R = rot_z(0.3) @ rot_y(-0.2) @ rot_x(1.1)
    >>> rpy_from_matrix(R).round(12).tolist()
    [1.1, -0.2, 0.3]
    """
    M = np.asarray(R, dtype=np.float64)
    cp = math.hypot(M[0, 0], M[1, 0])
    pitch = math.atan2(-M[2, 0], cp)
    if cp > 1e-12:
        roll = math.atan2(M[2, 1], M[2, 2])
        yaw = math.atan2(M[1, 0], M[0, 0])
    else:  # gimbal lock: put everything into roll
        roll = math.atan2(-M[1, 2], M[1, 1])
        yaw = 0.0
    return np.array([roll, pitch, yaw])


def _clean(x: float) -> float:
    """Snap float noise (|x - round(x, 9)| < 1e-13) so the XML reads cleanly."""
    r = round(x, 9)
    return (r if abs(x - r) < 1e-13 else x) + 0.0


def _fmt(values: npt.ArrayLike) -> str:
    return " ".join(repr(_clean(float(v))) for v in np.ravel(values))


def _transform(p: npt.ArrayLike, R: npt.ArrayLike | None = None) -> NDArray[np.float64]:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


def _rot_z_to(direction: NDArray[np.float64]) -> NDArray[np.float64]:
    """A rotation whose z axis is ``direction`` (unit)."""
    z = direction / np.linalg.norm(direction)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _cylinder_between(p0: npt.ArrayLike, p1: npt.ArrayLike, radius: float, rgba: tuple[float, float, float, float],
                      name: str, *, collision: bool = True) -> Geom:
    a, b = np.asarray(p0, dtype=np.float64), np.asarray(p1, dtype=np.float64)
    d = b - a
    length = float(np.linalg.norm(d))
    return Geom("cylinder", _transform((a + b) / 2.0, _rot_z_to(d)), (radius, length), rgba,
                collision, name)


def _cylinder_along(centre: npt.ArrayLike, axis: npt.ArrayLike, radius: float, length: float,
                    rgba: tuple[float, float, float, float], name: str, *, collision: bool = True) -> Geom:
    return Geom("cylinder", _transform(centre, _rot_z_to(np.asarray(axis, dtype=np.float64))),
                (radius, length), rgba, collision, name)


def _inertial(geoms: tuple[Geom, ...], density: float, *, total_mass: float | None = None) -> Inertial | None:
    parts = [g for g in geoms if g.volume > 0]
    if not parts:
        return None
    masses = np.array([g.mass if g.mass is not None else density * g.volume for g in parts])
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
        inertia += R @ g.inertia_about_centre(float(mi)) @ R.T + mi * (np.dot(r, r) * np.eye(3) - np.outer(r, r))
    return Inertial(m, com, inertia)


def _dh_frames_at_zero(robot: RobotModel) -> NDArray[np.float64]:
    """DH frames 0..6 at the controller zero, shape (7, 4, 4), in the base frame."""
    frames = [np.eye(4)]
    theta = robot.dh_sign * 0.0 + robot.dh_offset
    for i in range(6):
        ct, st = math.cos(theta[i]), math.sin(theta[i])
        ca, sa = math.cos(robot.dh_alpha[i]), math.sin(robot.dh_alpha[i])
        A = np.array([[ct, -st * ca, st * sa, robot.dh_a[i] * ct],
                      [st, ct * ca, -ct * sa, robot.dh_a[i] * st],
                      [0.0, sa, ca, robot.dh_d[i]], [0.0, 0.0, 0.0, 1.0]])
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
        poses: dict[str, NDArray[np.float64]] = {"base_link": np.broadcast_to(np.eye(4), (*batch, 4, 4))}
        index = {n: i for i, n in enumerate(self.joint_names)}
        for j in self.joints:
            T = poses[j.parent] @ j.origin
            if j.type == "revolute":
                assert j.axis is not None
                T = T @ _axis_angle_transforms(j.axis, qa[..., index[j.name]])
            poses[j.child] = T
        return poses

    # ------------------------------------------------------------------ URDF / xacro
    def to_urdf(self) -> str:
        """The description as a URDF document (a string)."""
        return self._urdf(xacro=False)

    def to_xacro(self) -> str:
        """The description as a xacro file with the tool (and the support) as arguments.

        Arguments: ``tool_x tool_y tool_z`` [m], ``tool_roll tool_pitch tool_yaw`` [rad]
        (defaults: this description's tool) and ``with_support`` (default true). Run
        ``xacro comau_smartsix.urdf.xacro tool_z:=0.106`` to get the URDF.
        """
        return self._urdf(xacro=True)

    def _urdf(self, *, xacro: bool) -> str:
        ns = ' xmlns:xacro="http://www.ros.org/wiki/xacro"' if xacro else ""
        out = [
            '<?xml version="1.0"?>',
            "<!-- Generated by sloshlab from its robot data (sloshlab describe); do not edit."
            f" Robot: {escape(self.robot.description)}. -->",
            f'<robot name="{self.name}"{ns}>',
        ]
        tool_xyz = self.tool[:3, 3]
        tool_rpy = rpy_from_matrix(self.tool[:3, :3])
        if xacro:
            for key, val in zip(("tool_x", "tool_y", "tool_z", "tool_roll", "tool_pitch", "tool_yaw"),
                                (*tool_xyz, *tool_rpy), strict=True):
                out.append(f'  <xacro:arg name="{key}" default="{_fmt([val])}"/>')
                out.append(f'  <xacro:property name="{key}" value="$(arg {key})"/>')
            out.append('  <xacro:arg name="with_support" default="true"/>')
        materials: dict[tuple[float, float, float, float], str] = {}
        for lk in self.links:
            for g in lk.geoms:
                materials.setdefault(g.rgba, f"mat_{len(materials)}")
        for rgba, mname in materials.items():
            out.append(f'  <material name="{mname}"><color rgba="{_fmt(rgba)}"/></material>')
        support_links = self._support_links()
        for lk in self.links:
            if xacro and lk.name in support_links:
                continue  # emitted inside the xacro:if below
            out.extend(self._urdf_link(lk, materials, xacro=xacro))
        for j in self.joints:
            if xacro and j.child in support_links:
                continue
            out.extend(self._urdf_joint(j, xacro=xacro))
        if xacro and self.support is not None:
            out.append('  <xacro:if value="$(arg with_support)">')
            for lk in self.links:
                if lk.name in self._support_links():
                    out.extend("  " + s for s in self._urdf_link(lk, materials, xacro=True))
            for j in self.joints:
                if j.child in self._support_links():
                    out.extend("  " + s for s in self._urdf_joint(j, xacro=True))
            out.append("  </xacro:if>")
        out.append("</robot>")
        return "\n".join(out) + "\n"

    def _tool_subtree(self) -> set[str]:
        names = {"tcp"}
        for j in self.joints:
            if j.parent in names:
                names.add(j.child)
        return names

    def _support_links(self) -> set[str]:
        return self._tool_subtree() - {"tcp"}

    def _urdf_link(self, lk: Link, materials: dict[tuple[float, float, float, float], str], *,
                   xacro: bool) -> list[str]:
        if not lk.geoms and lk.inertial is None:
            return [f'  <link name="{lk.name}"/>']
        lines = [f'  <link name="{lk.name}">']
        if lk.inertial is not None:
            ine = lk.inertial
            I = ine.inertia
            lines += [
                "    <inertial>",
                f'      <origin xyz="{_fmt(ine.com)}" rpy="0 0 0"/>',
                f'      <mass value="{_fmt([ine.mass])}"/>',
                f'      <inertia ixx="{_fmt([I[0, 0]])}" ixy="{_fmt([I[0, 1]])}" ixz="{_fmt([I[0, 2]])}"'
                f' iyy="{_fmt([I[1, 1]])}" iyz="{_fmt([I[1, 2]])}" izz="{_fmt([I[2, 2]])}"/>',
                "    </inertial>",
            ]
        for g in lk.geoms:
            xyz, rpy = _fmt(g.pose[:3, 3]), _fmt(rpy_from_matrix(g.pose[:3, :3]))
            size = g.size
            if xacro and lk.name == "support" and g.name == "column":
                # The column joins the flange plate and the tray: its length follows tool_z.
                t = self.support.tray_thickness if self.support is not None else 0.0
                xyz = f"0 0 ${{-(max(tool_z, {t + 0.002!r}) + {t!r}) / 2}}"
                shape = (f'<cylinder radius="{_fmt([size[0]])}" '
                         f'length="${{max(tool_z - {t!r}, 0.002)}}"/>')
            elif g.kind == "cylinder":
                shape = f'<cylinder radius="{_fmt([size[0]])}" length="{_fmt([size[1]])}"/>'
            elif g.kind == "box":
                shape = f'<box size="{_fmt(size)}"/>'
            else:
                shape = f'<sphere radius="{_fmt([size[0]])}"/>'
            origin = f'<origin xyz="{xyz}" rpy="{rpy}"/>'
            gname = f"{lk.name}_{g.name}"  # unique in the document (MuJoCo's URDF import wants it)
            lines.append(f'    <visual name="{gname}">{origin}<geometry>{shape}</geometry>'
                         f'<material name="{materials[g.rgba]}"/></visual>')
            if g.collision:
                lines.append(f'    <collision name="{gname}">{origin}<geometry>{shape}</geometry></collision>')
        lines.append("  </link>")
        return lines

    def _urdf_joint(self, j: Joint, *, xacro: bool) -> list[str]:
        if xacro and j.name == "tool_joint":
            origin = ('<origin xyz="${tool_x} ${tool_y} ${tool_z}" '
                      'rpy="${tool_roll} ${tool_pitch} ${tool_yaw}"/>')
        else:
            origin = (f'<origin xyz="{_fmt(j.origin[:3, 3])}" '
                      f'rpy="{_fmt(rpy_from_matrix(j.origin[:3, :3]))}"/>')
        lines = [f'  <joint name="{j.name}" type="{j.type}">', f"    {origin}",
                 f'    <parent link="{j.parent}"/>', f'    <child link="{j.child}"/>']
        if j.type == "revolute":
            assert j.axis is not None
            lines.append(f'    <axis xyz="{_fmt(j.axis)}"/>')
            lines.append(f'    <limit lower="{_fmt([j.lower])}" upper="{_fmt([j.upper])}" '
                         f'velocity="{_fmt([j.velocity])}" effort="{_fmt([j.effort])}"/>')
        lines.append("  </joint>")
        return lines

    # ------------------------------------------------------------------ MJCF
    def to_mjcf(self, *, timestep: float = 0.002, kp: npt.ArrayLike | None = None,
                kv: npt.ArrayLike | None = None, floor: bool = True,
                exclude: Sequence[tuple[str, str]] = ()) -> str:
        """The description as a MuJoCo MJCF model with position servos (a string).

        Parameters
        ----------
        timestep : float, optional
            Physics step [s] (default 2 ms, the controller cycle).
        kp, kv : array-like, shape (6,), optional
            Servo stiffness [N m/rad] and the gain of the velocity feed-forward servo
            [N m s/rad]; default :meth:`servo_gains`.
        floor : bool, optional
            Add a floor plane at z = 0.
        exclude : sequence of (str, str), optional
            Body pairs whose contacts are ignored (MJCF ``<contact><exclude>``), e.g. the
            pairs of primitives that overlap at q = 0 (see
            :func:`sloshlab.simulation.physics.spurious_contact_pairs`).

        Notes
        -----
        Modelling choices (see ``docs/notes/issue-8.md``): implicit-fast integrator; every
        moving body has ``gravcomp="1"`` (the drive compensates gravity, as a real
        controller does). Collision bits: arm geoms ``contype=1 conaffinity=1``, support,
        container and cameras ``2/1``, floor ``4/3``: the arm collides with itself (minus
        parent-child pairs and ``exclude``), the support with the arm and the floor, and
        the parts of the support (rigidly joined) not with each other. Quaternions are
        written in MuJoCo's (w, x, y, z) order.
        """
        kp_a, kv_a = self.servo_gains()
        if kp is not None:
            kp_a = np.asarray(kp, dtype=np.float64)
        if kv is not None:
            kv_a = np.asarray(kv, dtype=np.float64)
        support_links = self._support_links()
        children: dict[str, list[Joint]] = {}
        for j in self.joints:
            children.setdefault(j.parent, []).append(j)
        links = {lk.name: lk for lk in self.links}
        arm_index = {n: i for i, n in enumerate(self.joint_names)}
        cams = {f"{c.name}_optical_frame": c for c in (self.support.cameras if self.support else ())}
        out = [
            f'<mujoco model="{self.name}">',
            f"  <!-- Generated by sloshlab from its robot data; do not edit. {escape(self.robot.description)} -->",
            '  <compiler angle="radian" autolimits="true"/>',
            f'  <option timestep="{timestep!r}" integrator="implicitfast"/>',
            '  <visual><quality shadowsize="0" offsamples="4"/><headlight ambient="0.35 0.35 0.35" '
            'diffuse="0.5 0.5 0.5"/><global offwidth="1920" offheight="1080"/></visual>',
            "  <asset>",
            '    <texture name="grid" type="2d" builtin="checker" rgb1=".55 .57 .6" rgb2=".45 .47 .5" '
            'width="300" height="300"/>',
            '    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0"/>',
            '    <texture name="sky" type="skybox" builtin="gradient" rgb1=".75 .8 .88" rgb2=".25 .28 .35" '
            'width="64" height="64"/>',
            "  </asset>",
            "  <worldbody>",
            '    <light name="sun" pos="1 -1 4" dir="-0.25 0.25 -1" directional="true" diffuse="0.6 0.6 0.6"/>',
        ]
        if floor:
            out.append('    <geom name="floor" type="plane" size="3 3 0.05" material="grid" '
                       'contype="4" conaffinity="3"/>')

        def emit(body: str, depth: int, joint: Joint | None) -> None:
            pad = "  " * depth
            attrs = f'name="{body}"'
            if joint is not None:
                T = joint.origin
                quat = quat_wxyz_from_xyzw(quat_from_matrix(T[:3, :3]))
                attrs += f' pos="{_fmt(T[:3, 3])}" quat="{_fmt(quat)}"'
                if body != "base_link":
                    attrs += ' gravcomp="1"'
            out.append(f"{pad}<body {attrs}>")
            lk = links[body]
            if lk.inertial is not None:
                ine = lk.inertial
                I = ine.inertia
                full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
                out.append(f'{pad}  <inertial pos="{_fmt(ine.com)}" mass="{_fmt([ine.mass])}" '
                           f'fullinertia="{_fmt(full)}"/>')
            if joint is not None and joint.type == "revolute":
                assert joint.axis is not None
                i = arm_index[joint.name]
                out.append(f'{pad}  <joint name="{joint.name}" type="hinge" axis="{_fmt(joint.axis)}" '
                           f'range="{_fmt([joint.lower, joint.upper])}" armature="{_fmt([self.armature[i]])}" '
                           f'damping="0.5"/>')
            for g in lk.geoms:
                quat = quat_wxyz_from_xyzw(quat_from_matrix(g.pose[:3, :3]))
                if g.kind == "cylinder":
                    size = _fmt([g.size[0], g.size[1] / 2.0])
                elif g.kind == "box":
                    size = _fmt(np.asarray(g.size) / 2.0)
                else:
                    size = _fmt(g.size)
                if not g.collision:
                    bits = 'contype="0" conaffinity="0"'
                elif body in support_links:
                    bits = 'contype="2" conaffinity="1"'
                else:
                    bits = 'contype="1" conaffinity="1"'
                out.append(f'{pad}  <geom name="{body}/{g.name}" type="{g.kind}" size="{size}" '
                           f'pos="{_fmt(g.pose[:3, 3])}" quat="{_fmt(quat)}" rgba="{_fmt(g.rgba)}" '
                           f'{bits} mass="0" group="{1 if g.rgba[3] < 1 else 0}"/>')
            out.append(f'{pad}  <site name="{body}" size="0.005" rgba="1 0 0 0" group="4"/>')
            if body in cams:
                cam = cams[body]
                K = cam.intrinsics
                # OpenCV optical frame (z forward, y down) -> MuJoCo camera (-z forward, y up).
                out.append(
                    f'{pad}  <camera name="{cam.name}" pos="0 0 0" quat="0 1 0 0" '
                    f'resolution="{K.width} {K.height}" sensorsize="{_fmt([K.width * 1e-5, K.height * 1e-5])}" '
                    f'focalpixel="{_fmt([K.fx, K.fy])}" '
                    f'principalpixel="{_fmt([K.cx - (K.width - 1) / 2.0, (K.height - 1) / 2.0 - K.cy])}"/>')
            if body == "support":
                out.append(f'{pad}  <light name="support_light" pos="0 0 0.45" dir="0 0 -1" '
                           'diffuse="0.5 0.5 0.5" cutoff="70"/>')
            for cj in children.get(body, []):
                emit(cj.child, depth + 1, cj)
            out.append(f"{pad}</body>")

        emit("base_link", 2, Joint("base", "fixed", "world", "base_link", np.eye(4)))
        reach = float(self.robot.opw.c2 + self.robot.opw.c3) / 1.237
        out.append(f'    <camera name="overview" mode="targetbody" target="link_3" '
                   f'pos="{_fmt(np.array([2.0, -1.7, 1.5]) * reach)}"/>')
        out.append("  </worldbody>")
        if exclude:
            out.append("  <contact>")
            out.extend(f'    <exclude body1="{a}" body2="{b}"/>' for a, b in exclude)
            out.append("  </contact>")
        out.append("  <actuator>")
        for i, n in enumerate(self.joint_names):
            j = next(jj for jj in self.joints if jj.name == n)
            out.append(f'    <position name="{n}_pos" joint="{n}" kp="{_fmt([kp_a[i]])}" '
                       f'ctrlrange="{_fmt([j.lower, j.upper])}"/>')
        for i, n in enumerate(self.joint_names):
            out.append(f'    <velocity name="{n}_vel" joint="{n}" kv="{_fmt([kv_a[i]])}"/>')
        out.append("  </actuator>")
        out.append("</mujoco>")
        return "\n".join(out) + "\n"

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
                out[i] += lk.inertial.mass * float(np.dot(r_perp, r_perp)) + float(axis @ Iw @ axis)
        return out

    def servo_gains(self, *, bandwidth: float = 2 * math.pi * 12.0,
                    damping_ratio: float = 1.0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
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


def _axis_angle_transforms(axis: NDArray[np.float64], angle: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation about a unit axis by angles (...) as transforms (..., 4, 4) (Rodrigues)."""
    a = np.asarray(angle, dtype=np.float64)
    k = axis
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    s, c = np.sin(a)[..., None, None], np.cos(a)[..., None, None]
    R = np.eye(3) + s * K + (1.0 - c) * (K @ K)
    T = np.zeros((*a.shape, 4, 4))
    T[..., :3, :3] = R
    T[..., 3, 3] = 1.0
    return T


def build_description(robot: RobotModel | str, *, tool: Tool | npt.ArrayLike | None = None,
                      support: ContainerSupport | None = DEFAULT_SUPPORT) -> RobotDescription:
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
    points = [F[i][:3, 3] for i in range(7)]  # joint i+1 sits at the origin of DH frame i
    links: list[Link] = []
    joints: list[Joint] = []

    base_geoms = (
        Geom("cylinder", _transform((0.0, 0.0, 0.125 * rb.dh_d[0])), (r_base, 0.25 * rb.dh_d[0]), _GREY,
             True, "pedestal"),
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
            geoms = [_cylinder_along(A + 0.3 * (B - A), axis, 1.2 * r_arm, 0.4 * rb.dh_d[0], _GREY, "turret")]
        if np.linalg.norm(B - A) > 1e-6:
            # link_1 starts on top of the pedestal (it cannot touch the floor)
            A0 = A + 0.25 * (B - A) if i == 0 else A
            geoms.append(_cylinder_between(A0, B, r, _ORANGE, "segment_d"))
        if np.linalg.norm(C - B) > 1e-6:
            geoms.append(_cylinder_between(B, C, r, _ORANGE, "segment_a"))
        if i == 5:
            geoms.append(_cylinder_along(C, axis, 1.4 * r, 0.01, _LIGHT, "flange_plate"))
        gt = tuple(geoms)
        links.append(Link(f"link_{i + 1}", gt, _inertial(gt, LINK_DENSITY)))
        joints.append(Joint(rb.joint_names[i], "revolute", "base_link" if i == 0 else f"link_{i}",
                            f"link_{i + 1}", origin, axis, float(rb.joint_limits[i, 0]),
                            float(rb.joint_limits[i, 1]), float(rb.velocity_limits[i]), float(effort[i])))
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
            body_R = cam2tcp[:3, :3] @ np.array([[0.0, -1.0, 0.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0]])
            link_T = _transform(cam2tcp[:3, 3], body_R)
            joints.append(Joint(f"{cam.name}_joint", "fixed", "support", f"{cam.name}_link", link_T))
            optical = np.linalg.inv(link_T) @ cam2tcp
            joints.append(Joint(f"{cam.name}_optical_joint", "fixed", f"{cam.name}_link",
                                f"{cam.name}_optical_frame", optical))
    return RobotDescription(rb, np.array(T_tool), support, tuple(links), tuple(joints), armature)


def _support_links(s: ContainerSupport, T_tool: NDArray[np.float64]) -> list[Link]:
    R, t = s.container_radius, s.tray_thickness
    wall_r = R + s.wall_thickness
    tool_len = float(np.linalg.norm(T_tool[:3, 3]))
    container_geoms = (
        Geom("cylinder", _transform((0, 0, s.container_height / 2)), (wall_r, s.container_height), _GLASS,
             True, "wall", s.container_mass),
        Geom("cylinder", _transform((0, 0, s.fill_height / 2)), (R, s.fill_height), _WATER, False, "liquid",
             s.liquid_mass),
    )
    column_len = max(tool_len - t, 0.002)
    support_geoms: list[Geom] = [
        Geom("cylinder", _transform((0, 0, -t / 2)), (wall_r + 0.012, t), _SUPPORT, True, "tray"),
        Geom("cylinder", _transform((0, 0, -(max(tool_len, t + 0.002) + t) / 2)), (s.column_radius, column_len),
             _SUPPORT, True, "column"),
    ]
    cams = []
    for cam in s.cameras:
        ca, sa = math.cos(cam.azimuth), math.sin(cam.azimuth)
        r0, r1 = wall_r + 0.008, cam.distance + 0.02
        support_geoms.append(Geom(
            "box", _transform(((r0 + r1) / 2 * ca, (r0 + r1) / 2 * sa, -t / 2),
                              np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1.0]])),
            (r1 - r0, 0.02, t), _SUPPORT, True, f"arm_{cam.name}"))
        support_geoms.append(Geom(
            "box", _transform((r1 * ca, r1 * sa, (cam.height - 0.03) / 2)),
            (0.012, 0.012, cam.height - 0.03 + t), _SUPPORT, True, f"post_{cam.name}"))
        # GoPro Hero 8 body, about 66 x 49 x 28 mm, behind the optical centre.
        cam_geoms = (Geom("box", _transform((-0.016, 0.0, 0.0)), (0.028, 0.066, 0.049), _CAMERA, True,
                          "body", s.camera_mass),
                     Geom("cylinder", _transform((0.0, 0.0, 0.0), np.array([[0, 0, 1.0], [0, 1, 0], [-1, 0, 0]])),
                          (0.011, 0.006), _GREY, False, "lens", 1e-3))
        cams.append(Link(f"{cam.name}_link", cam_geoms, _inertial(cam_geoms, 1.0)))
        cams.append(Link(f"{cam.name}_optical_frame"))
    sg = tuple(support_geoms)
    return [Link("container", container_geoms, _inertial(container_geoms, 1.0)),
            Link("support", sg, _inertial(sg, _SUPPORT_DENSITY, total_mass=s.support_mass)), *cams]
