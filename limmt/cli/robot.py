"""``limmt robot``: the robots limmt knows (``info``: joints, limits, bodies, feet and model files)."""

from __future__ import annotations

import click
from rich.table import Table

from limmt.cli.common import ListingGroup, json_option, out, print_json, print_table


@click.group(cls=ListingGroup)
def robot() -> None:
    """The robots limmt knows: joints, limits, bodies and model files."""


@robot.command("info")
@click.argument("name", default="g1")
@click.option("--variant", help="A reduced joint set, e.g. 23dof.")
@json_option
def robot_info(name: str, variant: str | None, json_: bool) -> None:
    """Show a robot's model file, joints with their limits, bodies, feet and mass."""
    from limmt.robot.model import load_mujoco
    from limmt.robot.spec import load_robot

    spec = load_robot(name)
    model = load_mujoco(name, variant=variant, scene=False)
    joints = set(spec.joint_names if variant is None else spec.variant_joint_names(variant))
    info = {
        "name": spec.name,
        "description": spec.description,
        "variant": variant,
        "mjcf": str((spec.folder / spec.mjcf).resolve()),
        "scene": str((spec.folder / spec.scene).resolve()),
        "nq": int(model.nq),
        "mass": float(model.body_mass.sum()),
        "joints": [{"name": j.name, "range": [j.lower, j.upper], "velocity_limit": j.velocity_limit,
                    "effort_limit": j.effort_limit} for j in spec.joints if j.name in joints],
        "bodies": [model.body(b).name for b in range(1, model.nbody)],
        "feet": {side: foot.model_dump() for side, foot in spec.feet.items()},
        "key_bodies": list(spec.key_bodies),
        "variants": {v: list(spec.variant_joint_names(v)) for v in spec.variants},
    }
    if json_:
        print_json(info)
        return
    out.print(f"[bold]{spec.name}[/bold]{f' ({variant})' if variant else ''}: {spec.description}; "
              f"{len(info['joints'])} joints, {len(info['bodies'])} bodies, {info['mass']:.2f} kg", highlight=False)
    out.print(f"model: {info['mjcf']}", highlight=False)
    table = Table("joint", "range (rad)", "velocity (rad/s)", "effort (N·m)")
    for j in info["joints"]:
        table.add_row(j["name"], f"{j['range'][0]:+.3f} .. {j['range'][1]:+.3f}", f"{j['velocity_limit']:g}",
                      f"{j['effort_limit']:g}")
    print_table(table)
    out.print("feet: " + ", ".join(f"{side} ({foot['body']})" for side, foot in info["feet"].items()),
              highlight=False)
