"""Extracts what dcil's Fetch environment needs from the two wheels ci.sh downloads:
libmujoco 3.17.0 from `mujoco` (Apache-2.0) and the Fetch robot model, meshes and licence from
`gymnasium-robotics` (MIT). Usage: extract_assets.py MUJOCO_WHEEL ROBOTICS_WHEEL OUT_DIR."""
import pathlib
import sys
import zipfile

mj, rb, out = sys.argv[1], sys.argv[2], pathlib.Path(sys.argv[3])
with zipfile.ZipFile(mj) as z:
    (out / "lib" / "libmujoco.so.3.17.0").write_bytes(z.read("mujoco/libmujoco.so.3.17.0"))
root = "gymnasium_robotics/envs/assets/"
keep = ("fetch/robot.xml", "fetch/shared.xml", "textures/block.png", "LICENSE.md")
with zipfile.ZipFile(rb) as z:
    for name in z.namelist():
        rel = name[len(root):]
        if name.startswith(root) and (rel in keep or rel.startswith("stls/fetch/")):
            path = out / "assets" / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(z.read(name))
