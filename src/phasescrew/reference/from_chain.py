"""Pinocchio's model of a chain built from the chain's own data (``addJoint`` / ``appendBodyToJoint``).

A chain read from a URDF has Pinocchio's own model of that URDF (:func:`.pinocchio_model.build_model`,
``buildModelFromXML``). A chain read from anything else -- an MJCF file (:func:`phasescrew.model.load_mjcf`),
a chain made in code -- has no text Pinocchio can read the way phasescrew did, so the reference is Pinocchio's
algorithms (RNEA, CRBA, ABA, their derivatives) on a ``pinocchio.Model`` assembled joint by joint from the
chain's record: this is what "the reference on MJCF" means. It does not make Pinocchio part of the engine (the
engine never sees this model) and it checks the engine's recursions, not the reading; the reading is checked
against MuJoCo's compiler (:func:`phasescrew.peers.mjcf_reading.compare_reading`).

What each joint becomes, from the chain's data only (home frames, home screws, body inertias)
    ====================== ==========================================================================
    chain joint type       Pinocchio joint
    ====================== ==========================================================================
    revolute               ``JointModelRZ`` in a frame at the joint's origin whose ``e_z`` is the axis
                           (the home screw's angular part)
    continuous             ``JointModelRUBZ`` in that frame (``q = (cos, sin)`` there)
    prismatic              ``JointModelPZ`` in that frame (the screw's linear part)
    planar                 ``JointModelPlanar``, placed at the plane frame (the chain's joint frame)
    floating               ``JointModelFreeFlyer``
    spherical              ``JointModelSpherical`` (``q`` the quaternion ``(x, y, z, w)``, ``v`` the
                           child-frame angular velocity: the chain's own coordinates)
    ====================== ==========================================================================

Aligned joints rather than ``JointModelRevoluteUnaligned``: Pinocchio 4.1's ``computeKineticEnergy`` leaves
a ``RevoluteUnaligned`` joint's armature out of the energy (measured: the aligned and prismatic joints
include it, as ``crba`` and ``rnea`` do for all), and its ``RevoluteUnboundedUnaligned`` takes no axis.

Joints are added depth first (Pinocchio's algorithms need each subtree's coordinates contiguous). Each
joint's placement is its home frame in its parent joint's home frame (``H_parent^-1 H_j``; the world
for a root) and its body is ``appendBodyToJoint`` of the body's mass, centre of mass and rotational inertia
about it, moved from the world (where the chain keeps them, about the origin or the subtree's reference point)
into the joint frame. Far from the origin the chain's data about each root's reference point are used (the
``*_ref`` fields), so the placements below a root carry no large translation. Mimic joints are added as
independent joints (the uncoupled model, as for a URDF: :class:`.conventions.Conventions` maps them);
armature and gravity are set by :func:`.pinocchio_model.reference_model`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.record import Chain

__all__ = ["model_from_chain"]


def _frames_and_inertias(chain: Chain):
    """``(frames, m, h, I)`` about each joint's reference point (zero when none), with the points themselves."""
    if chain.reference_points is None:
        n = chain.n_joints
        return (np.asarray(chain.joint_frames), np.asarray(chain.first_moments),
                np.asarray(chain.rotational_inertias), np.asarray(chain.home_screws), np.zeros((n, 3)))
    return (np.asarray(chain.joint_frames_ref), np.asarray(chain.first_moments_ref),
            np.asarray(chain.rotational_inertias_ref), np.asarray(chain.home_screws_ref),
            np.asarray(chain.reference_points))


def _axis_frame(chain: Chain, j: int, screws: np.ndarray) -> np.ndarray:
    """The rotation of a 1-DoF joint's Pinocchio frame: any right-handed frame whose ``e_z`` is the joint's world
    axis (the home screw's angular part, or linear part for a prismatic joint), completed from ``e_x`` (``e_y``
    when the axis is within 26 degrees of ``e_x``): well conditioned for every axis."""
    s = screws[chain.column_index[j]]
    u = s[3:] if chain.joint_types[j] == "prismatic" else s[:3]
    u = u / np.linalg.norm(u)
    a = np.array([1.0, 0.0, 0.0]) if abs(u[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    b1 = a - (a @ u) * u
    b1 /= np.linalg.norm(b1)
    return np.column_stack([b1, np.cross(u, b1), u])


def _joint_model(pin: Any, chain: Chain, j: int) -> Any:
    t = chain.joint_types[j]
    return {"floating": pin.JointModelFreeFlyer, "spherical": pin.JointModelSpherical, "planar": pin.JointModelPlanar,
            "prismatic": pin.JointModelPZ, "continuous": pin.JointModelRUBZ}.get(t, pin.JointModelRZ)()


def _body_inertia(pin: Any, m: float, h: np.ndarray, I_o: np.ndarray, R: np.ndarray, p: np.ndarray) -> Any:
    """``pinocchio.Inertia`` of a body given about the point the positions are taken from, in the frame ``(R, p)``.

    ``h = m c`` and ``I_o`` about that point (world axes): the inertia about the centre of mass is
    ``I_c = I_o - m (|c|^2 1 - c c^T)`` (the parallel-axis theorem), rotated into the frame, ``R^T I_c R``,
    with the centre ``R^T (c - p)``. A massless body keeps its rotational inertia (``c`` taken at the point).
    """
    if m > 0.0:
        c = h / m
        I_c = I_o - m * (float(c @ c) * np.eye(3) - np.outer(c, c))
    else:
        c, I_c = np.zeros(3), I_o
    local = R.T @ I_c @ R
    return pin.Inertia(float(m), R.T @ (c - p), 0.5 * (local + local.T))


def _depth_first(chain: Chain) -> list[int]:
    """The chain's joints in depth-first preorder (children in chain order): Pinocchio's algorithms take each
    subtree's velocity coordinates to be contiguous, which the chain's own order (siblings first) need not be."""
    out: list[int] = []
    stack = [j for j in reversed(range(chain.n_joints)) if chain.parents[j] < 0]
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(reversed(chain.children[j]))
    return out


def model_from_chain(pin: Any, chain: Chain) -> Any:
    """Pinocchio's model of ``chain`` assembled from the chain's data (see the module docstring).

    Parameters
    ----------
    pin : object
        The ``pinocchio`` module.
    chain : Chain
        Any chain (URDF, MJCF, made in code); its joint names become Pinocchio's.

    Returns
    -------
    object
        A ``pinocchio.Model`` with one joint per chain joint (mimic joints independent), placements and
        bodies as in the module docstring; armature zero and Pinocchio's default gravity (set by
        :func:`.pinocchio_model.reference_model`).
    """
    frames, h_all, I_all, screws, points = _frames_and_inertias(chain)
    model = pin.Model()
    model.name = chain.name
    ids: dict[int, int] = {}
    rot: dict[int, np.ndarray] = {}
    for j in _depth_first(chain):
        F = np.asarray(frames[j], dtype=float)
        R, p = F[:3, :3], F[:3, 3]
        if chain.joint_types[j] in ("revolute", "continuous", "prismatic"):
            R = _axis_frame(chain, j, screws)
        rot[j] = R
        parent = chain.parents[j]
        if parent < 0:
            placement = pin.SE3(R, p + points[j])
            parent_id = 0
        else:
            Rp, pp = rot[parent], np.asarray(frames[parent], dtype=float)[:3, 3]
            placement = pin.SE3(Rp.T @ R, Rp.T @ (p - pp))
            parent_id = ids[parent]
        jid = model.addJoint(parent_id, _joint_model(pin, chain, j), placement, chain.joint_names[j])
        ids[j] = jid
        model.appendBodyToJoint(jid, _body_inertia(pin, float(chain.masses[j]), np.asarray(h_all[j], float),
                                                   np.asarray(I_all[j], float), R, p), pin.SE3.Identity())
    _add_body_frames(pin, chain, model, ids, rot, frames)
    return model


def _add_body_frames(pin: Any, chain: Chain, model: Any, ids: dict[int, int], rot: dict[int, np.ndarray],
                     frames: np.ndarray) -> None:
    """One ``BODY`` frame per chain frame (every link, named as the file names it), as Pinocchio's URDF reader
    gives one per link: on its body's joint at the link's home pose relative to that joint's home frame
    (``H_j^-1 H_f``, both about the joint's reference point when the chain keeps one), or on the universe at
    the link's world pose for a link fixed to the world."""
    placements = chain.frame_placements if chain.frame_placements_ref is None else chain.frame_placements_ref
    for f, name in enumerate(chain.frame_names):
        j = chain.frame_bodies[f]
        if j < 0:
            H = np.asarray(chain.frame_placements[f], dtype=float)
            placement, parent = pin.SE3(H[:3, :3], H[:3, 3]), 0
        else:
            H = np.asarray(placements[f], dtype=float)
            R, p = rot[j], np.asarray(frames[j], dtype=float)[:3, 3]
            placement, parent = pin.SE3(R.T @ H[:3, :3], R.T @ (H[:3, 3] - p)), ids[j]
        model.addFrame(pin.Frame(name, parent, 0, placement, pin.FrameType.BODY))
