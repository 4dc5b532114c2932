"""A URDF of the planar chain: links as boxes along x, revolute joints about z named joint1..jointn
(the names /joint_states uses), frames base -> link1 -> ... -> linkn -> tip as /tf has them."""

from __future__ import annotations

from xjac.arrays import FloatArray
from xjac.kinematics.chain import Chain

WIDTH = 0.05  # of each link's box, as a fraction of the longest link


_ESCAPES = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}


def quoteattr(text: str) -> str:
    """An XML attribute value in double quotes (xml.sax.saxutils.quoteattr's escaping; that module
    pulls in urllib and http at import, 20 ms of every `xjac plan`)."""
    return '"' + "".join(_ESCAPES.get(c, c) for c in text) + '"'


def urdf(chain: Chain, name: str, joint_limits: FloatArray | None = None) -> str:
    """The robot description (URDF XML) of the chain; joints are `continuous` without limits."""
    width = WIDTH * float(chain.links.max())
    parts = [f'<?xml version="1.0"?>\n<robot name={quoteattr(name)}>', '  <link name="base"/>']
    for k, length in enumerate(chain.links.tolist(), start=1):
        parts.append(
            f'  <link name="link{k}">\n'
            f'    <visual>\n      <origin xyz="{length / 2!r} 0 0" rpy="0 0 0"/>\n'
            f'      <geometry><box size="{length!r} {width!r} {width!r}"/></geometry>\n'
            f'      <material name="link"><color rgba="0.2 0.45 0.8 1"/></material>\n    </visual>\n  </link>'
        )
        parent = "base" if k == 1 else f"link{k - 1}"
        offset = 0.0 if k == 1 else float(chain.links[k - 2])
        kind = "continuous" if joint_limits is None else "revolute"
        limit = ""
        if joint_limits is not None:
            low, high = (float(v) for v in joint_limits[k - 1])
            limit = f'\n    <limit lower="{low!r}" upper="{high!r}" effort="0" velocity="0"/>'
        parts.append(
            f'  <joint name="joint{k}" type="{kind}">\n    <parent link="{parent}"/>\n    <child link="link{k}"/>\n'
            f'    <origin xyz="{offset!r} 0 0" rpy="0 0 0"/>\n    <axis xyz="0 0 1"/>{limit}\n  </joint>'
        )
    parts.append('  <link name="tip"/>')
    parts.append(
        f'  <joint name="tip" type="fixed">\n    <parent link="link{chain.n}"/>\n    <child link="tip"/>\n'
        f'    <origin xyz="{float(chain.links[-1])!r} 0 0" rpy="0 0 0"/>\n  </joint>'
    )
    parts.append("</robot>\n")
    return "\n".join(parts)
