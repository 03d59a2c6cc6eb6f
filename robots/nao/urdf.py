"""The NAO right arm as a URDF, written from robot.yaml (App. B link lengths, Table B.8
ranges, NAO's masses, the reflected motor inertia). Simple shapes: the official meshes
cannot be installed here. The red hand marker is a link of the model."""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

ARM = ("RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw")
# joint -> (parent link, child link)
LINKS = {"RShoulderPitch": ("torso", "RShoulder"), "RShoulderRoll": ("RShoulder", "RBicep"),
         "RElbowYaw": ("RBicep", "RElbow"), "RElbowRoll": ("RElbow", "RForeArm"),
         "RWristYaw": ("RForeArm", "r_wrist")}


def _v(xs) -> str:
    return " ".join(f"{x:.6g}" for x in xs)


def _inertial(mass, inertia, xyz=(0, 0, 0), scale=1.0, floor=0.0) -> str:
    ixx, iyy, izz = (max(i * scale, floor) for i in inertia)
    return (f'<inertial><origin xyz="{_v(xyz)}"/><mass value="{mass:.6g}"/>'
            f'<inertia ixx="{ixx:.6g}" iyy="{iyy:.6g}" izz="{izz:.6g}" ixy="0" ixz="0" '
            f'iyz="0"/></inertial>')


def _shape(geometry: str, xyz=(0, 0, 0), rpy=(0, 0, 0), rgba=(0.85, 0.85, 0.85, 1),
           material="white", collide=True) -> str:
    origin = f'<origin xyz="{_v(xyz)}" rpy="{_v(rpy)}"/>'
    visual = (f'<visual>{origin}<geometry>{geometry}</geometry><material name="{material}">'
              f'<color rgba="{_v(rgba)}"/></material></visual>')
    collision = f'<collision>{origin}<geometry>{geometry}</geometry></collision>' if collide else ""
    return visual + collision


def marker_offset(config: dict, model: str) -> tuple:
    """Where the marker sits in the hand's (r_wrist) frame."""
    arm = config["models"][model]["arm"]
    return (arm["hand_offset_x"], 0.0, -arm["hand_offset_z"])


def right_arm(config: dict, model: str) -> str:
    """The URDF text of the right arm of NAO ``model`` (v3.2 or v3.3)."""
    m = config["models"][model]
    arm, limits = m["arm"], m["limits"]
    links, joints = config["links"], config["joints"]
    scale = float(config["inertia_scale"])
    floor = float(config.get("inertia_floor", 0.0))
    marker = config["marker"]
    ua, la = arm["upper_arm_length"], arm["lower_arm_length"]
    hx, hz = arm["hand_offset_x"], arm["hand_offset_z"]
    half_pi = 1.5707963
    body = {
        "torso": _inertial(links["torso"]["mass"], links["torso"]["inertia"], (0, 0, 0.04))
        + _shape('<box size="0.1 0.16 0.2"/>', (0, 0, 0.04), material="torso"),
        "RShoulder": _inertial(links["RShoulder"]["mass"], links["RShoulder"]["inertia"],
                               scale=scale, floor=floor)
        + _shape('<sphere radius="0.022"/>', collide=False),
        "RBicep": _inertial(links["RBicep"]["mass"], links["RBicep"]["inertia"], (ua / 2, 0, 0),
                            scale=scale, floor=floor)
        + _shape(f'<cylinder radius="0.02" length="{ua:.6g}"/>', (ua / 2, 0, 0), (0, half_pi, 0),
                 collide=False),
        "RElbow": _inertial(links["RElbow"]["mass"], links["RElbow"]["inertia"], scale=scale, floor=floor)
        + _shape('<sphere radius="0.018"/>', collide=False),
        "RForeArm": _inertial(links["RForeArm"]["mass"], links["RForeArm"]["inertia"],
                              (la / 2, 0, 0), scale=scale, floor=floor)
        + _shape(f'<cylinder radius="0.017" length="{la:.6g}"/>', (la / 2, 0, 0),
                 (0, half_pi, 0), collide=False),
        # the hand, with the red marker on its back at the hand frame (Table B.4 offsets)
        "r_wrist": _inertial(links["r_wrist"]["mass"], links["r_wrist"]["inertia"],
                             (hx / 2, 0, -hz / 2), scale=scale, floor=floor)
        + _shape(f'<box size="{hx:.6g} 0.03 0.045"/>', (hx / 2, 0, -hz / 2), collide=False)
        + _shape(f'<sphere radius="{marker["radius"]:.6g}"/>', (hx, 0, -hz), rgba=marker["rgba"],
                 material="marker_red", collide=False),
    }
    origins = {"RShoulderPitch": (0, -arm["shoulder_offset_y"], arm["shoulder_offset_z"]),
               "RShoulderRoll": (0, 0, 0), "RElbowYaw": (ua, -arm["elbow_offset_y"], 0),
               "RElbowRoll": (0, 0, 0), "RWristYaw": (la, 0, 0)}
    out = [f'<?xml version="1.0"?>\n<robot name={quoteattr("nao_right_arm_" + model)}>']
    for name, xml in body.items():
        out.append(f'  <link name="{name}">{xml}</link>')
    for j in ARM:
        parent, child = LINKS[j]
        lo, hi = limits[j]
        spec = joints[j]
        out.append(
            f'  <joint name="{j}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{_v(origins[j])}"/><axis xyz="{_v(spec["axis"])}"/>'
            f'<limit lower="{lo}" upper="{hi}" effort="{spec["effort"]}" '
            f'velocity="{spec["velocity"]}"/>'
            f'</joint>')
    out.append("</robot>\n")
    return "\n".join(out)
