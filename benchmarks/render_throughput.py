"""Throughput of the camera sensor: env steps/s with rendered features and with pixel observations, and the cost of
one render of the render-only scene against one render of the FULL simulation scene (arm included), at 128x128 and
at the scenario's native size, for both robots. Prints a Markdown table.

    python3 benchmarks/render_throughput.py [--steps 200] [--native-steps 40] [--robots free panda] [--out FILE]
                                            [--markdown docs/benchmarks.md]

``--markdown PATH`` also writes the tables between ``<!-- render_throughput:begin -->`` and
``<!-- render_throughput:end -->`` of PATH (``benchmarks/markdown_block.py``).

Both renders use the same camera, TinyRenderer, ``ER_NO_SEGMENTATION_MASK`` and ``shadow=0``; the full scene is a
:class:`vs_gym.plants.panda.PandaPlant`'s own client (table, target, obstacles, arm meshes, camera housing) posed
at the same camera pose (for the free camera, a Panda scene with the arm at its seed configuration). "empty scene"
is the floor: ``getCameraImage`` on a client with no bodies (PyBullet clearing and copying its buffers, ~20-25 ns
per pixel), which bounds the full/render ratio at large sizes.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import vs_gym  # noqa: E402
from vs_gym.imaging import render_scene as render  # noqa: E402
from vs_gym.imaging import sim_scene as scene

sys.path.insert(0, str(Path(__file__).resolve().parent))
import markdown_block  # noqa: E402

#: the clock: process CPU time by default (PyBullet DIRECT renders in this process), so that other work on a shared
#: machine does not count; ``--clock wall`` for wall-clock time
CLOCK = {"cpu": time.process_time, "wall": time.perf_counter}
_clock = CLOCK["cpu"]


def _steps_per_second(env: gym.Env, steps: int, seed: int = 0) -> tuple[float, dict[str, Any]]:
    rng = np.random.default_rng(seed)
    env.reset(seed=seed)
    links = 0
    t0 = _clock()
    for _ in range(steps):
        a = rng.uniform(-0.3, 0.3, size=6).astype(np.float32)
        _, _, terminated, truncated, _ = env.step(a)
        sensor = getattr(env.unwrapped, "_sensor", None)
        links += int(getattr(sensor, "links_in_view", 0) > 0)
        if terminated or truncated:
            env.reset()
    dt = _clock() - t0
    return steps / dt, {"link_frames": links}


def _render_ms(fn: Any, repeats: int) -> float:
    fn()
    t0 = _clock()
    for _ in range(repeats):
        fn()
    return (_clock() - t0) / repeats * 1e3


def bench_one(env_id: str, robot: str, size: tuple[int, int] | None, steps: int, ref_plant: Any) -> dict[str, Any]:
    kw: dict[str, Any] = {"robot": robot, "image_size": size}
    row: dict[str, Any] = {"env": env_id.split("/")[1], "robot": robot}
    repeats = max(5, steps // 10)
    envs = {
        "rendered": gym.make(env_id, feature_source="rendered", **kw),
        "pixels": gym.make(env_id, obs_mode="pixels", **kw),
    }
    row["link_frames"] = 0
    for mode, env in envs.items():
        row[f"{mode}_sps"], extra = _steps_per_second(env, steps)
        row["link_frames"] += extra["link_frames"]
    # one render of each scene at the same camera pose (the pixel env's current pose)
    u = envs["pixels"].unwrapped
    cTo = u.plant.cTo
    cam = u._sensor.camera
    row["size"] = f"{cam.width}x{cam.height}"
    for mode, env in envs.items():
        sensor = env.unwrapped._sensor
        row[f"{mode}_ms"] = _render_ms(lambda s=sensor: s.render(cTo), repeats)
    plant = u.plant if robot == "panda" else ref_plant
    wTc = u._sensor.camera_pose(cTo)

    def full() -> None:
        plant.sync_bodies()
        render.render_client(plant.client, cam, wTc)

    row["full_ms"] = _render_ms(full, repeats)
    empty = scene.connect()  # the floor: TinyRenderer clearing and copying buffers with nothing to draw
    row["empty_ms"] = _render_ms(lambda: render.render_client(empty, cam, wTc), repeats)
    scene.disconnect(empty)
    for env in envs.values():
        env.close()
    env = gym.make(env_id, **kw)
    row["analytic_sps"], _ = _steps_per_second(env, steps)
    env.close()
    return row


def bench_arm_in_view(env_id: str, size: tuple[int, int] | None) -> dict[str, Any]:
    """One frame with the Panda's links in view (a camera 0.6 m in front of the elbow, looking at it, and three
    more viewpoints around the arm): the render scene with its low-poly stand-ins shown (full image, no window)
    against the full simulation scene, at the same pose."""
    from vs_gym.plants.panda import PandaPlant

    env = gym.make(env_id, robot="panda", obs_mode="pixels", image_size=size)
    env.reset(seed=0)
    u = env.unwrapped
    sensor, plant = u._sensor, u.plant
    cam = sensor.camera
    assert isinstance(plant, PandaPlant)
    F = sensor.arm.kin.fk(plant.joint_positions())
    rng = np.random.default_rng(0)
    views = [render.look_at(F[4][:3, 3] + np.array([0.6, 0.0, 0.0]), F[4][:3, 3])]
    for _ in range(3):
        look = F[int(rng.integers(1, 8))][:3, 3]
        d = rng.normal(size=3)
        d[2] = abs(d[2])
        views.append(render.look_at(look + 0.6 * d / np.linalg.norm(d), look))
    rs_ms, full_ms, links = [], [], []
    plant.sync_bodies()
    for wTv in views:
        def stand_ins(w: Any = wTv) -> None:
            sensor.arm.update(w, cam, np.inf)
            sensor.render_scene.render(cam, w, background=True, analytic_body=False)

        rs_ms.append(_render_ms(stand_ins, 10))
        links.append(sensor.arm.update(wTv, cam, np.inf))
        full_ms.append(_render_ms(lambda w=wTv: render.render_client(plant.client, cam, w), 10))
    env.close()
    return {"env": env_id.split("/")[1], "size": f"{cam.width}x{cam.height}", "render_ms": float(np.median(rs_ms)),
            "full_ms": float(np.median(full_ms)), "links": f"{min(links)}-{max(links)}",
            "ratio": float(np.median(np.array(full_ms) / np.array(rs_ms)))}


def main(argv: list[str] | None = None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200, help="env steps per configuration at 128x128")
    ap.add_argument("--native-steps", type=int, default=40, help="env steps per configuration at native size")
    ap.add_argument("--robots", nargs="+", default=["free", "panda"])
    ap.add_argument("--envs", nargs="+", default=list(vs_gym.ENV_IDS))
    ap.add_argument("--out", default=None, help="also write the table to this file")
    ap.add_argument("--clock", choices=sorted(CLOCK), default="cpu", help="process CPU time (default) or wall time")
    markdown_block.add_option(ap, "render_throughput")
    args = ap.parse_args(argv)
    if args.markdown is not None:
        markdown_block.check(args.markdown, "render_throughput")  # fail before measuring, not after
    global _clock  # noqa: PLW0603
    _clock = CLOCK[args.clock]
    from vs_gym.plants.panda import PandaPlant

    rows = []
    for env_id in args.envs:
        ref = PandaPlant(vs_gym.load_scenario(vs_gym.ENV_SCENARIOS[env_id]))
        for robot in args.robots:
            for size, steps in (((128, 128), args.steps), (None, args.native_steps)):
                rows.append(bench_one(env_id, robot, size, steps, ref))
        ref.close()
    lines = [
        f"Render throughput ({platform.processor() or platform.machine()}, {time.strftime('%Y-%m-%d %H:%M')}; "
        f"{args.clock} clock; steps/s include the whole env step; render ms = one frame)",
        "",
        "| env | robot | image | analytic steps/s | rendered-features steps/s | pixels steps/s | "
        "render ms (features / pixels) | empty scene ms | full scene ms | full / render (features / pixels) | "
        "frames with arm in view |",
        "|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['env']} | {r['robot']} | {r['size']} | {r['analytic_sps']:.0f} | {r['rendered_sps']:.0f} | "
            f"{r['pixels_sps']:.0f} | {r['rendered_ms']:.2f} / {r['pixels_ms']:.2f} | {r['empty_ms']:.2f} | "
            f"{r['full_ms']:.2f} | "
            f"{r['full_ms'] / r['rendered_ms']:.1f}x / {r['full_ms'] / r['pixels_ms']:.1f}x | {r['link_frames']} |"
        )
    if "panda" in args.robots:
        lines += [
            "",
            "Panda links in view (4 viewpoints around the arm; medians): render scene with stand-ins vs full scene",
            "",
            "| env | image | stand-ins shown | render ms | full scene ms | full / render |",
            "|---|---|---:|---:|---:|---:|",
        ]
        for size in ((128, 128), None):
            r = bench_arm_in_view(args.envs[0], size)
            lines.append(f"| {r['env']} | {r['size']} | {r['links']} | {r['render_ms']:.2f} | {r['full_ms']:.2f} | "
                         f"{r['ratio']:.1f}x |")
    table = "\n".join(lines)
    print(table)
    if args.out:
        with open(args.out, "w") as fh:
            fh.write(table + "\n")
    if args.markdown is not None:
        markdown_block.publish(args.markdown, "render_throughput", __file__, argv, table)
    return table


if __name__ == "__main__":
    main()
