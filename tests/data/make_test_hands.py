#!/usr/bin/env python3
"""Writes the test hands and objects of tests/data (issue 15: hands and objects unlike the default).

Run from anywhere: python3 tests/data/make_test_hands.py. The outputs are committed; this script
says how they were made. Hands (URDF + hand JSON in the project's format, plus a scene config):
  pinch2   a 6-axis arm, 2 opposed fingers of 2 phalanges, pads on the distal links
  quad3    a 6-axis arm, 4 fingers of 3 phalanges (12 finger joints), pads on the middle and
           distal phalanges (m_c = 8)
  five_light  the 7-axis arm, 4 fingers of 3 phalanges and an opposed thumb with abduction,
           phalanges of 5-15 g, pads on the 5 fingertips and 2 proximal phalanges (m_c = 7)
The 6-axis arm is the default arm with shoulder_roll fixed at its home angle (so the default
home posture holds for the remaining axes). Objects: a bracket with an inner corner and a torus
(meshes), a 2 mm plate, a 30 cm sphere, a 30 cm bar and a 1 cm cube, beside the built-in set.
Units: SI (m, kg, kg m^2, rad).
"""
import json
import math
import os
import re

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
DEFAULT_URDF = os.path.join(ROOT, "assets", "robots", "graspd_arm_hand.urdf")
DEFAULT_HAND = os.path.join(ROOT, "assets", "robots", "graspd_hand.json")
SHOULDER_ROLL_HOME = 1.4627


def arm_and_palm(six_axis):
    """The default URDF up to and including the palm link (arm, flange, palm)."""
    text = open(DEFAULT_URDF).read()
    end = text.index("</link>", text.index('<link name="palm">')) + len("</link>")
    head = text[text.index("<robot"):end]
    head = re.sub(r'<robot name="[^"]*">', "", head)
    if six_axis:
        # shoulder_roll fixed at its home angle: a fixed joint turned about its axis (z).
        pattern = r'<joint name="shoulder_roll" type="revolute">.*?</joint>'
        fixed = ('<joint name="shoulder_roll_fixed" type="fixed">\n'
                 '    <parent link="shoulder_pitch_link"/>\n    <child link="upper_arm"/>\n'
                 f'    <origin xyz="0 0 0" rpy="0 0 {SHOULDER_ROLL_HOME}"/>\n  </joint>')
        head, n = re.subn(pattern, fixed, head, flags=re.S)
        assert n == 1
    return head.strip()


def cylinder_x_inertia(mass, radius, length):
    """Solid cylinder along x about its centre: (ixx, iyy, izz)."""
    axial = mass * radius * radius / 2.0
    transverse = mass * (3.0 * radius * radius + length * length) / 12.0
    return axial, transverse, transverse


def link_xml(name, mass, radius, length, tip):
    ixx, iyy, izz = cylinder_x_inertia(mass, radius, length + (radius if tip else 0.0))
    com = length / 2.0
    geoms = [(f'<origin xyz="{com:.6g} 0 0" rpy="0 1.5708 0"/>',
              f'<cylinder radius="{radius:.6g}" length="{length:.6g}"/>')]
    if tip:
        geoms.append((f'<origin xyz="{length:.6g} 0 0" rpy="0 0 0"/>', f'<sphere radius="{radius:.6g}"/>'))
    body = "".join(f"""
    <visual>
      {o}
      <geometry>{g}</geometry>
    </visual>
    <collision>
      {o}
      <geometry>{g}</geometry>
    </collision>""" for o, g in geoms)
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="{com:.6g} 0 0" rpy="0 0 0"/>
      <mass value="{mass:.6g}"/>
      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>
    </inertial>{body}
  </link>"""


def joint_xml(name, parent, child, xyz, yaw, axis, lower, upper, effort, damping):
    return f"""  <joint name="{name}" type="revolute">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{xyz[0]:.6g} {xyz[1]:.6g} {xyz[2]:.6g}" rpy="0 0 {yaw:.7g}"/>
    <axis xyz="{axis}"/>
    <limit lower="{lower}" upper="{upper}" effort="{effort:.4g}" velocity="10"/>
    <dynamics damping="{damping:.4g}" friction="0"/>
  </joint>"""


PHALANX_NAMES = {2: ["proximal", "distal"], 3: ["proximal", "middle", "distal"]}


def finger(f):
    """URDF text, joint names and link names of one finger description."""
    name, parts, joints, links = f["name"], [], [], []
    parent, xyz, yaw = "palm", f["mount_m"], f["yaw_rad"]
    radius = f["radius_m"]
    if f.get("abduction"):
        base = f"{name}_base"
        bm = f["base_mass_kg"]
        parts.append(joint_xml(f"{name}_rot", parent, base, xyz, yaw, "0 0 1", -0.6, 0.6,
                               f["effort_Nm"][0], f["damping"]))
        ixx = bm * (3 * 0.011 ** 2 + 0.018 ** 2) / 12.0
        parts.append(f"""  <link name="{base}">
    <inertial>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <mass value="{bm:.6g}"/>
      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{ixx:.6g}" iyz="0" izz="{bm * 0.011 ** 2 / 2:.6g}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.009" rpy="0 0 0"/>
      <geometry><cylinder radius="0.011" length="0.018"/></geometry>
    </collision>
  </link>""")
        joints.append(f"{name}_rot")
        parent, xyz, yaw = base, (0.0, 0.0, 0.0), 0.0
    names = PHALANX_NAMES[len(f["lengths_m"])]
    for i, (length, mass) in enumerate(zip(f["lengths_m"], f["masses_kg"])):
        link = f"{name}_{names[i]}"
        lower, upper = (-0.2, 1.7) if i == 0 else (0.0, 1.8)
        parts.append(joint_xml(f"{name}_flex{i + 1}", parent, link, xyz, yaw, "0 -1 0", lower, upper,
                               f["effort_Nm"][min(i + 1, len(f["effort_Nm"]) - 1)], f["damping"]))
        parts.append(link_xml(link, mass, radius, length, i == len(f["lengths_m"]) - 1))
        joints.append(f"{name}_flex{i + 1}")
        links.append((link, length))
        parent, xyz, yaw = link, (length, 0.0, 0.0), 0.0
    return "\n".join(parts), joints, links


def pad(link, length, radius, distal):
    return {"name": link, "link": link, "position_m": [round(0.8 * length if distal else 0.6 * length, 5), 0.0, radius],
            "normal": [0, 0, 1], "radius_m": 0.008 if radius >= 0.008 else 0.006, "enabled": True}


def write_hand(name, comment, six_axis, fingers, pad_links, grasp_centre):
    urdf_parts, hand_fingers, pads, home = [], [], [], {}
    default_home = json.load(open(DEFAULT_HAND))["home"]
    for f in fingers:
        text, joints, links = finger(f)
        urdf_parts.append(text)
        hand_fingers.append({"name": f["name"], "joints": joints})
        for j in joints:
            home[j] = 0.0 if j.endswith("_rot") else 0.3
        for i, (link, length) in enumerate(links):
            distal = i == len(links) - 1
            if distal or link in pad_links:
                pads.append(pad(link, length, f["radius_m"], distal))
    for j, v in default_home.items():
        if j.startswith(("shoulder", "elbow", "wrist")) and not (six_axis and j == "shoulder_roll"):
            home[j] = v
    urdf = (f'<?xml version="1.0"?>\n<!-- {comment}\n     Written by tests/data/make_test_hands.py. -->\n'
            f'<robot name="{name}">\n  {arm_and_palm(six_axis)}\n' + "\n".join(urdf_parts) + "\n</robot>\n")
    robots = os.path.join(HERE, "robots")
    open(os.path.join(robots, f"{name}.urdf"), "w").write(urdf)
    hand = {"urdf": f"{name}.urdf", "palm_link": "palm", "grasp_centre_palm_m": grasp_centre,
            "fingers": hand_fingers, "pads": pads, "home": home}
    open(os.path.join(robots, f"{name}.json"), "w").write(json.dumps(hand, indent=2) + "\n")
    scene = json.load(open(os.path.join(ROOT, "assets", "config", "default.json")))
    scene["hand"] = f"../robots/{name}.json"
    scene["objects"] = "../objects/objects.json"
    open(os.path.join(HERE, "config", f"{name}.json"), "w").write(json.dumps(scene, indent=2) + "\n")


def hands():
    write_hand(
        "pinch2", "Test hand pinch2: a 6-axis arm (the default arm, shoulder_roll fixed) and two opposed "
        "two-phalanx fingers.", True,
        [{"name": "front", "mount_m": (0.08, 0.0, 0.0), "yaw_rad": 0.0, "radius_m": 0.009,
          "lengths_m": [0.045, 0.035], "masses_kg": [0.035, 0.025], "effort_Nm": [1.0, 1.5, 0.8], "damping": 0.005},
         {"name": "back", "mount_m": (0.0, 0.0, 0.0), "yaw_rad": math.pi, "radius_m": 0.009,
          "lengths_m": [0.045, 0.035], "masses_kg": [0.035, 0.025], "effort_Nm": [1.0, 1.5, 0.8], "damping": 0.005}],
        set(), [0.04, 0.0, 0.05])
    quad = []
    for label, x, yaw in (("front", 0.08, 0.0), ("back", 0.0, math.pi)):
        for side, y in (("a", 0.022), ("b", -0.022)):
            quad.append({"name": f"{label}_{side}", "mount_m": (x, y, 0.0), "yaw_rad": yaw, "radius_m": 0.008,
                         "lengths_m": [0.032, 0.026, 0.022], "masses_kg": [0.02, 0.015, 0.012],
                         "effort_Nm": [1.0, 1.2, 0.8], "damping": 0.003})
    write_hand(
        "quad3", "Test hand quad3: a 6-axis arm (the default arm, shoulder_roll fixed) and four three-phalanx "
        "fingers in two opposed pairs, pads on the middle and distal phalanges.", True,
        quad, {f["name"] + "_middle" for f in quad}, [0.04, 0.0, 0.05])
    five = []
    for i, y in enumerate((-0.03, -0.01, 0.01, 0.03)):
        five.append({"name": ["index", "middle", "ring", "little"][i], "mount_m": (0.08, y, 0.0), "yaw_rad": 0.0,
                     "radius_m": 0.007, "lengths_m": [0.03, 0.024, 0.02], "masses_kg": [0.015, 0.008, 0.005],
                     "effort_Nm": [0.5, 0.6, 0.3], "damping": 0.001})
    five.append({"name": "thumb", "mount_m": (0.005, 0.0, 0.0), "yaw_rad": math.pi, "abduction": True,
                 "base_mass_kg": 0.008, "radius_m": 0.008, "lengths_m": [0.032, 0.026, 0.022],
                 "masses_kg": [0.015, 0.01, 0.006], "effort_Nm": [0.5, 0.8, 0.4], "damping": 0.001})
    write_hand(
        "five_light", "Test hand five_light: the 7-axis arm, four three-phalanx fingers and an opposed thumb "
        "with abduction; phalanges of 5-15 g, pads on the fingertips and two proximal phalanges.", False,
        five, {"index_proximal", "thumb_proximal"}, [0.045, 0.0, 0.05])


# ---------------------------------------------------------------------------------------------
# Meshes (closed, counter-clockwise seen from outside).

def write_obj(path, comment, vertices, faces):
    with open(path, "w") as f:
        f.write(f"# {comment}\n# Written by tests/data/make_test_hands.py.\n")
        for v in vertices:
            f.write("v %.6f %.6f %.6f\n" % v)
        for t in faces:
            f.write("f %d %d %d\n" % (t[0] + 1, t[1] + 1, t[2] + 1))


def extrude_polygon(poly, width):
    """A prism: the counter-clockwise polygon (x, z) extruded along y over [-width/2, width/2]."""
    n = len(poly)
    # y grows away from a viewer looking along -y? Build with the x-z polygon in the x-y plane, then
    # map (x, y_profile, depth) -> (x, depth, y_profile) flipping orientation, fixed by reversing.
    vs = [(x, -width / 2, z) for x, z in poly] + [(x, width / 2, z) for x, z in poly]
    faces = []
    # Caps: the polygon is convex-decomposable by a fan only if star-shaped from vertex 0 (true for an L).
    for i in range(1, n - 1):
        faces.append((0, i, i + 1))            # y = -w/2 side
        faces.append((n, n + i + 1, n + i))    # y = +w/2 side
    for i in range(n):
        j = (i + 1) % n
        faces.append((i, n + i, n + j))
        faces.append((i, n + j, j))
    return vs, fix_orientation(vs, faces)


def fix_orientation(vs, faces):
    """Flips every face if the signed volume is negative (keeps the input consistent)."""
    vol = 0.0
    for a, b, c in faces:
        ax, ay, az = vs[a]
        bx, by, bz = vs[b]
        cx, cy, cz = vs[c]
        vol += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return faces if vol > 0 else [(a, c, b) for a, b, c in faces]


def meshes():
    out = os.path.join(HERE, "meshes")
    # A bracket: two 6 cm legs, 1 cm thick, 4 cm wide; the inner corner at (0.01, 0.01) in x-z.
    # Polygon from the corner vertex (0, 0), star-shaped from it.
    leg, t = 0.06, 0.01
    poly = [(0.0, 0.0), (leg, 0.0), (leg, t), (t, t), (t, leg), (0.0, leg)]
    vs, fs = extrude_polygon(poly, 0.04)
    write_obj(os.path.join(out, "bracket.obj"),
              "An L bracket: legs 6 cm long along x and z, 1 cm thick, 4 cm wide (y); inner corner at x = z = 1 cm",
              vs, fs)
    # A torus: ring radius 3.5 cm, tube radius 1.2 cm, axis z.
    big, small, nu, nv = 0.035, 0.012, 32, 12
    vs = []
    for i in range(nu):
        u = 2 * math.pi * i / nu
        for j in range(nv):
            v = 2 * math.pi * j / nv
            r = big + small * math.cos(v)
            vs.append((r * math.cos(u), r * math.sin(u), small * math.sin(v)))
    fs = []
    for i in range(nu):
        for j in range(nv):
            a = i * nv + j
            b = ((i + 1) % nu) * nv + j
            c = ((i + 1) % nu) * nv + (j + 1) % nv
            d = i * nv + (j + 1) % nv
            fs += [(a, b, c), (a, c, d)]
    write_obj(os.path.join(out, "torus.obj"), "A torus: ring radius 3.5 cm, tube radius 1.2 cm, axis z", vs,
              fix_orientation(vs, fs))


def objects():
    builtin = json.load(open(os.path.join(ROOT, "assets", "objects", "objects.json")))
    for o in builtin:
        if "mesh" in o:
            o["mesh"] = "../../../assets/objects/" + o["mesh"]
    extra = [
        {"name": "bracket", "mesh": "../meshes/bracket.obj", "scale": 1.0, "mass_kg": 0.1, "color": "#9a9aa8"},
        {"name": "torus", "mesh": "../meshes/torus.obj", "scale": 1.0, "mass_kg": 0.08, "color": "#c07a3c"},
        {"name": "plate", "shape": {"type": "box", "half_extents_m": [0.06, 0.04, 0.001]}, "mass_kg": 0.04,
         "color": "#a0a0a0"},
        {"name": "big_sphere", "shape": {"type": "sphere", "radius_m": 0.15}, "mass_kg": 0.3, "color": "#e07050"},
        {"name": "bar", "shape": {"type": "box", "half_extents_m": [0.15, 0.0125, 0.0125]}, "mass_kg": 0.2,
         "color": "#6a6ad0"},
        {"name": "small_cube", "shape": {"type": "box", "half_extents_m": [0.005, 0.005, 0.005]}, "mass_kg": 0.008,
         "color": "#50b050"},
    ]
    os.makedirs(os.path.join(HERE, "objects"), exist_ok=True)
    open(os.path.join(HERE, "objects", "objects.json"), "w").write(json.dumps(builtin + extra, indent=2) + "\n")
    scene = json.load(open(os.path.join(ROOT, "assets", "config", "default.json")))
    scene["hand"] = "../../../assets/robots/graspd_hand.json"
    scene["objects"] = "../objects/objects.json"
    open(os.path.join(HERE, "config", "default_hand_test_objects.json"), "w").write(json.dumps(scene, indent=2) + "\n")


if __name__ == "__main__":
    hands()
    meshes()
    objects()
