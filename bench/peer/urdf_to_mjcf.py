#!/usr/bin/env python3
"""Writes a MuJoCo MJCF model of graspd's default world from the URDF and the scene files.

The same world as graspd's ODE one (engine/world/world.cpp): the 7-axis arm and the 3-finger,
8-joint hand of assets/robots/graspd_arm_hand.urdf with the URDF's masses, inertias, collision
primitives (hand-link cylinders at least as long as wide become capsules, as in graspd), joint
limits and damping; the robot's root fixed to the world; the default object (a sphere) as a
free body on the table of assets/config/default.json. 15 hinges + 6 of the free joint: 21 DOF.

Contacts as in graspd: robot links never touch robot links; the robot touches the table and
the object; the object touches the table. Every hinge holds the home posture of
assets/robots/graspd_hand.json with a PD actuator (the gains of bench/world_bench.cpp: arm 300,
wrist 60, fingers 3 N m/rad), so `mujoco-testspeed` steps the world at rest in the home pose.
MuJoCo resets to qpos0, so each hinge's `ref` is its home angle and the body frames are
written at that angle (MJCF's meaning of ref: the joint value of the model as written).

Usage: python3 bench/peer/urdf_to_mjcf.py [OUT]   (default bench/peer/graspd_world.xml)
Standard library only.
"""
import json
import math
import os
import sys
import xml.etree.ElementTree as ET

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))


def mat_mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def rpy_matrix(r, p, y):
    """URDF rpy: fixed-axis x, then y, then z: R = Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def axis_angle_matrix(axis, angle):
    n = math.sqrt(sum(a * a for a in axis))
    x, y, z = (a / n for a in axis)
    c, s = math.cos(angle), math.sin(angle)
    t = 1 - c
    return [[t * x * x + c, t * x * y - s * z, t * x * z + s * y],
            [t * x * y + s * z, t * y * y + c, t * y * z - s * x],
            [t * x * z - s * y, t * y * z + s * x, t * z * z + c]]


def quat(m):
    """(w, x, y, z) of a rotation matrix."""
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = (0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s)
    elif m[0][0] > m[1][1] and m[0][0] > m[2][2]:
        s = math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2]) * 2
        q = ((m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s)
    elif m[1][1] > m[2][2]:
        s = math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2]) * 2
        q = ((m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s)
    else:
        s = math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1]) * 2
        q = ((m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s)
    return q


def fmt(values):
    return " ".join(f"{v:.9g}" for v in values)


def floats(text, default):
    return [float(v) for v in text.split()] if text else default


def origin_of(element):
    o = element.find("origin")
    if o is None:
        return [0, 0, 0], [0, 0, 0]
    return floats(o.get("xyz"), [0, 0, 0]), floats(o.get("rpy"), [0, 0, 0])


def add_geoms(body, link, hand_link):
    for c in link.findall("collision"):
        xyz, rpy = origin_of(c)
        g = c.find("geometry")[0]
        attrs = {"pos": fmt(xyz), "quat": fmt(quat(rpy_matrix(*rpy)))}
        if g.tag == "box":
            attrs.update(type="box", size=fmt(v / 2 for v in floats(g.get("size"), [])))
        elif g.tag == "sphere":
            attrs.update(type="sphere", size=fmt([float(g.get("radius"))]))
        elif g.tag == "cylinder":
            r, half = float(g.get("radius")), float(g.get("length")) / 2
            attrs.update(type="capsule" if hand_link and half >= r else "cylinder", size=fmt([r, half]))
        else:
            raise SystemExit(f"urdf_to_mjcf: link {link.get('name')}: geometry {g.tag} is not handled")
        attrs["class"] = "robot"
        ET.SubElement(body, "geom", attrs)


def add_inertial(body, link):
    i = link.find("inertial")
    if i is None:
        return
    xyz, rpy = origin_of(i)
    t = i.find("inertia")
    g = {k: float(t.get(k, 0)) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    inertia = [[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]]
    r = rpy_matrix(*rpy)  # the URDF's inertia is in the inertial frame: into the link frame
    inertia = mat_mul(mat_mul(r, inertia), [list(row) for row in zip(*r)])
    full = [inertia[0][0], inertia[1][1], inertia[2][2], inertia[0][1], inertia[0][2], inertia[1][2]]
    ET.SubElement(body, "inertial", {"pos": fmt(xyz), "mass": f"{float(i.find('mass').get('value')):.9g}",
                                     "fullinertia": fmt(full)})


def gains(joint_name, finger_joints):
    if joint_name in finger_joints:
        return 3.0, 0.002
    if joint_name.startswith("wrist"):
        return 60.0, 0.5
    return 300.0, 8.0


def main():
    out_path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "bench", "peer", "graspd_world.xml")
    scene = json.load(open(os.path.join(ROOT, "assets", "config", "default.json")))
    config_dir = os.path.join(ROOT, "assets", "config")
    hand = json.load(open(os.path.normpath(os.path.join(config_dir, scene["hand"]))))
    objects = json.load(open(os.path.normpath(os.path.join(config_dir, scene["objects"]))))
    urdf = ET.parse(os.path.join(os.path.dirname(os.path.normpath(os.path.join(config_dir, scene["hand"]))),
                                 hand["urdf"])).getroot()
    home = hand["home"]
    finger_joints = {j for f in hand["fingers"] for j in f["joints"]}
    palm = hand["palm_link"]

    links = {l.get("name"): l for l in urdf.findall("link")}
    children = {}
    for j in urdf.findall("joint"):
        children.setdefault(j.find("parent").get("link"), []).append(j)
    child_links = {j.find("child").get("link") for j in urdf.findall("joint")}
    root = next(name for name in links if name not in child_links)

    mj = ET.Element("mujoco", {"model": "graspd_default_world"})
    ET.SubElement(mj, "compiler", {"angle": "radian", "autolimits": "true", "fusestatic": "true"})
    # graspd's step: 1 ms. MuJoCo's own defaults otherwise (Newton solver, pyramidal cones).
    ET.SubElement(mj, "option", {"timestep": "0.001", "gravity": f"0 0 {-9.81}"})
    default = ET.SubElement(mj, "default")
    robot_class = ET.SubElement(default, "default", {"class": "robot"})
    ET.SubElement(robot_class, "geom", {"contype": "1", "conaffinity": "0", "friction": "1 0.005 0.0001"})
    world = ET.SubElement(mj, "worldbody")

    # The root link is fixed in the world (graspd: a kinematic body at world_T_robot_base).
    base = scene.get("world_T_robot_base", {"xyz": [0, 0, 0], "rpy": [0, 0, 0]})
    root_body = ET.SubElement(world, "body", {"name": root, "pos": fmt(base["xyz"]),
                                              "quat": fmt(quat(rpy_matrix(*base["rpy"])))})
    add_inertial(root_body, links[root])
    add_geoms(root_body, links[root], False)
    actuators = []

    def build(parent_body, link_name, below_palm):
        for j in children.get(link_name, []):
            child = j.find("child").get("link")
            xyz, rpy = origin_of(j)
            rotation = rpy_matrix(*rpy)
            jtype = j.get("type")
            axis = floats(j.find("axis").get("xyz") if j.find("axis") is not None else None, [1, 0, 0])
            q_home = home.get(j.get("name"), 0.0) if jtype == "revolute" else 0.0
            if jtype == "revolute":
                rotation = mat_mul(rotation, axis_angle_matrix(axis, q_home))
            body = ET.SubElement(parent_body, "body", {"name": child, "pos": fmt(xyz), "quat": fmt(quat(rotation))})
            add_inertial(body, links[child])
            hand_link = below_palm or child == palm
            if jtype == "revolute":
                limit = j.find("limit")
                dyn = j.find("dynamics")
                ET.SubElement(body, "joint", {
                    "name": j.get("name"), "type": "hinge", "axis": fmt(axis), "ref": f"{q_home:.9g}",
                    "range": f"{float(limit.get('lower')):.9g} {float(limit.get('upper')):.9g}",
                    "damping": f"{float(dyn.get('damping')) if dyn is not None else 0.0:.9g}"})
                kp, kd = gains(j.get("name"), finger_joints)
                actuators.append((j.get("name"), kp, kd, q_home, float(limit.get("effort"))))
            elif jtype != "fixed":
                raise SystemExit(f"urdf_to_mjcf: joint {j.get('name')}: type {jtype} is not handled")
            add_geoms(body, links[child], hand_link)
            build(body, child, hand_link)

    build(root_body, root, root == palm)

    table = scene["table"]
    hx, hy, hz = table["half_extents_m"]
    cx, cy = table["centre_xy_m"]
    ET.SubElement(world, "geom", {"name": "table", "type": "box", "size": fmt([hx, hy, hz]),
                                  "pos": fmt([cx, cy, table["height_m"] - hz]), "contype": "1", "conaffinity": "1",
                                  "friction": "1 0.005 0.0001"})
    obj = next(o for o in objects if o["name"] == scene["default_object"])
    if obj["shape"]["type"] != "sphere":
        raise SystemExit("urdf_to_mjcf: the default object is not a sphere")
    pose = scene["object_pose"]
    body = ET.SubElement(world, "body", {"name": obj["name"], "pos": fmt(pose["xyz"]),
                                         "quat": fmt(quat(rpy_matrix(*pose["rpy"])))})
    ET.SubElement(body, "freejoint", {"name": obj["name"] + "_free"})
    ET.SubElement(body, "geom", {"type": "sphere", "size": fmt([obj["shape"]["radius_m"]]), "mass": f"{obj['mass_kg']:.9g}",
                                 "contype": "1", "conaffinity": "1", "friction": "1 0.005 0.0001"})

    # PD to the home posture: force = kp ctrl + kp q_home - kp q - kd qdot (ctrl 0 holds home).
    act = ET.SubElement(mj, "actuator")
    for name, kp, kd, q_home, effort in actuators:
        ET.SubElement(act, "general", {"name": name, "joint": name, "gainprm": f"{kp:.9g}",
                                       "biastype": "affine", "biasprm": fmt([kp * q_home, -kp, -kd]),
                                       "ctrlrange": "-0.5 0.5", "forcerange": f"{-effort:.9g} {effort:.9g}"})

    ET.indent(mj)
    header = ("<!-- Generated by bench/peer/urdf_to_mjcf.py from assets/robots/graspd_arm_hand.urdf,\n"
              "     graspd_hand.json (home) and assets/config/default.json: graspd's default world for\n"
              "     mujoco-testspeed (scripts/bench.sh). Do not edit by hand: rerun the script. -->\n")
    with open(out_path, "w") as f:
        f.write(header + ET.tostring(mj, encoding="unicode") + "\n")
    print(f"urdf_to_mjcf: wrote {out_path} ({len(actuators)} hinges + a free object)")


if __name__ == "__main__":
    main()
