# Runs inside Blender (blender -b --factory-startup --python-exit-code 1 --python THIS -- ARGS), from
# tests/blender/addon_check.sh: installs blender/meshret_retarget.py, builds a scene from two
# characters (SOURCE.glb with an action, TARGET.glb at rest), runs the add-on's Retarget operator
# with meshret, and compares the target's posed joints under the new action with the joints of
# meshret's own BVH output of that run (tools/joint_positions), within --tolerance of the height.
#
#   ARGS: --addon meshret_retarget.py --meshret MESHRET --joint-positions JOINT_POSITIONS
#         --source SOURCE.glb --target TARGET.glb --work DIR [--tolerance 1e-3]
import argparse
import importlib.util
import json
import os
import subprocess
import sys

import numpy

# Blender's bugs worked around and import_character (tools/blender_scene.py).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools"))
from blender_scene import import_character  # noqa: E402

import bpy  # noqa: E402

p = argparse.ArgumentParser()
for name in ("--addon", "--meshret", "--joint-positions", "--source", "--target", "--work"):
    p.add_argument(name, required=True)
p.add_argument("--tolerance", type=float, default=1e-3)
a = p.parse_args(sys.argv[sys.argv.index("--") + 1:])

spec = importlib.util.spec_from_file_location("meshret_retarget", a.addon)
addon = importlib.util.module_from_spec(spec)
sys.modules["meshret_retarget"] = addon
spec.loader.exec_module(addon)
addon.register()

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = 30


source = import_character(a.source, "Performer")
target = import_character(a.target, "Receiver")
if target.animation_data:
    target.animation_data.action = None
s = scene.meshret
s.source, s.target, s.action = source, target, source.animation_data.action
s.method, s.refine, s.work_dir = "copy", 0, a.work
s.action.name = "Clip"

# A wrong program path: the error is reported and nothing changes.
addon.meshret_program = lambda context: "/nonexistent/meshret"
try:
    bpy.ops.meshret.retarget()
    raise SystemExit("a missing meshret program should have failed")
except RuntimeError as e:
    print(f"missing program reported: {str(e).strip()[:120]}")
assert target.animation_data is None or target.animation_data.action is None
addon.meshret_program = lambda context: a.meshret

# meshret's own error text reaches the UI: the model method with a checkpoint that does not exist.
s.method, s.model = "model", "/nonexistent/model.ckpt"
try:
    bpy.ops.meshret.retarget()
    raise SystemExit("a missing model should have failed")
except RuntimeError as e:
    assert "meshret retarget: " in str(e) and "model.ckpt" in str(e), str(e)
    print(f"meshret's error reported: {str(e).strip()[:160]}")
assert target.animation_data is None or target.animation_data.action is None
s.method, s.model = "copy", ""

assert bpy.ops.meshret.retarget() == {"FINISHED"}
action = target.animation_data.action
print(f"new action '{action.name}' on {target.name}, frames {tuple(action.frame_range)}")
assert action.name == "Clip on Receiver", action.name
assert "Clip on Receiver" in bpy.data.actions and len([o for o in bpy.data.objects if o.type == "ARMATURE"]) == 2

result = f"{a.work}/result.bvh"
frames = json.loads(subprocess.run([a.joint_positions, result, "0"], capture_output=True, text=True,
                                   check=True).stdout)["frames"]
picked = [0, frames // 2, frames - 1]
expected = json.loads(subprocess.run([a.joint_positions, result] + [str(f) for f in picked], capture_output=True,
                                     text=True, check=True).stdout)
# meshret's BVH (and tools/joint_positions) is in cm, Blender's scene from the glTF files in metres.
cm_per_unit = 100.0
worst, at = 0.0, ""
for frame, joints in expected["positions"].items():
    scene.frame_set(int(frame) + 1)  # the BVH's frame 0 is the action's frame 1
    for name, want in joints.items():
        bone = target.pose.bones.get(name)
        if bone is None:
            raise SystemExit(f"no bone {name} on the target")
        w = target.matrix_world @ bone.head
        got = cm_per_unit * numpy.array([w.x, w.z, -w.y])  # Blender's Z up to the project's Y up
        want = numpy.array(want)
        d = numpy.linalg.norm(got - want)
        if d > worst:
            worst, at = d, f"{name} at frame {frame}: Blender {got.round(4)}, meshret {want.round(4)}"
height = expected["height"]
print(f"largest joint difference {worst:.5g} = {worst / height:.2e} of the height ({at})")
ok = worst / height <= a.tolerance
print(f"addon check: {'OK' if ok else 'FAILED'} (tolerance {a.tolerance:g} of the height)")
if not ok:
    raise SystemExit(1)
