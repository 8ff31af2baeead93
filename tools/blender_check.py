# Runs inside Blender (blender -b --factory-startup --python-exit-code 1 --python THIS -- ARGS):
# imports a BVH and a glTF file written by meshret, prints each one's bones, frame range and
# posed joint positions, and compares the positions with the project's own forward kinematics
# (tools/joint_positions' JSON), and the skinned mesh Blender poses from the glTF file with the
# project's skinning (every 20th vertex: the distance to the nearest vertex Blender shows, since
# the importer may reorder vertices). Fails when anything is further off than --tolerance heights.
#
#   ARGS: --expected FILE.json --expected-mesh FILE.json --bvh FILE.bvh --glb FILE.glb [--tolerance 1e-3]
import argparse
import json
import os
import sys

import numpy

# Blender's bugs with Debian's Python and NumPy worked around (tools/blender_scene.py).
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blender_scene  # noqa: E402,F401

import bpy  # noqa: E402

args = argparse.ArgumentParser()
args.add_argument("--expected", required=True)
args.add_argument("--bvh", required=True)
args.add_argument("--glb", required=True)
args.add_argument("--expected-mesh", required=True)
args.add_argument("--tolerance", type=float, default=1e-3)
a = args.parse_args(sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else [])
expected = json.load(open(a.expected))
expected_mesh = json.load(open(a.expected_mesh))["vertices"]
fps = 1.0 / expected["frame_time"]


def import_file(path):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    # The glTF importer turns seconds into frames at the scene's rate.
    scene.render.fps = round(fps)
    scene.render.fps_base = round(fps) / fps
    if path.endswith(".bvh"):
        # Y up and -Z forward are the importer's defaults; frame 0 of the file becomes frame 1.
        bpy.ops.import_anim.bvh(filepath=path, frame_start=1, update_scene_fps=False, update_scene_duration=True)
        first, cm_per_unit = 1, 1.0
    else:
        bpy.ops.import_scene.gltf(filepath=path)
        first, cm_per_unit = 0, 100.0
    armatures = [o for o in bpy.data.objects if o.type == "ARMATURE"]
    if len(armatures) != 1:
        raise SystemExit(f"{path}: {len(armatures)} armatures imported, expected 1")
    return scene, armatures[0], first, cm_per_unit


worst_all = 0.0
for path in (a.bvh, a.glb):
    scene, arm, first, cm_per_unit = import_file(path)
    action = arm.animation_data.action if arm.animation_data else None
    meshes = [o.name for o in bpy.data.objects if o.type == "MESH"]
    frame_range = tuple(round(f, 3) for f in action.frame_range) if action else None
    print(f"{path}: {len(arm.data.bones)} bones, action {action.name if action else None} frames {frame_range},"
          f" meshes {meshes}")
    worst, worst_at = 0.0, ""
    for frame, joints in expected["positions"].items():
        scene.frame_set(int(frame) + first)
        for name, want in joints.items():
            bone = arm.pose.bones.get(name)
            if bone is None:
                raise SystemExit(f"{path}: no bone {name}")
            p = arm.matrix_world @ bone.head
            # Blender is Z up: its (x, y, z) is the project's (x, -z, y).
            got = (p.x * cm_per_unit, p.z * cm_per_unit, -p.y * cm_per_unit)
            d = sum((g - w) ** 2 for g, w in zip(got, want)) ** 0.5
            if d > worst:
                worst, worst_at = d, f"{name} at frame {frame}: Blender {tuple(round(g, 3) for g in got)}, meshret {tuple(want)}"
        if frame == next(iter(expected["positions"])):
            hand = arm.matrix_world @ arm.pose.bones["LeftHand"].head
            print(f"  LeftHand at frame {frame}: Blender ({hand.x:.4f}, {hand.y:.4f}, {hand.z:.4f}) -> "
                  f"meshret frame {tuple(round(c * cm_per_unit, 3) for c in (hand.x, hand.z, -hand.y))} cm, "
                  f"expected {tuple(joints['LeftHand'])}")
    print(f"  largest joint difference {worst:.5f} cm = {worst / expected['height']:.2e} of the height ({worst_at})")
    worst_all = max(worst_all, worst / expected["height"])
    if path == a.glb:
        # The posed mesh: Blender's evaluated (skinned) vertices against the project's skinning.
        meshes = [o for o in bpy.data.objects if o.type == "MESH"]
        if len(meshes) != 1:
            raise SystemExit(f"{path}: {len(meshes)} meshes imported, expected 1")
        worst_vertex = 0.0
        for frame, want in expected_mesh.items():
            scene.frame_set(int(frame) + first)
            evaluated = meshes[0].evaluated_get(bpy.context.evaluated_depsgraph_get())
            mesh = evaluated.to_mesh()
            got = numpy.array([tuple(meshes[0].matrix_world @ v.co) for v in mesh.vertices]) * cm_per_unit
            evaluated.to_mesh_clear()
            got = numpy.stack([got[:, 0], got[:, 2], -got[:, 1]], axis=1)
            for w in numpy.array(want):
                worst_vertex = max(worst_vertex, float(numpy.sqrt(((got - w) ** 2).sum(axis=1)).min()))
        print(f"  posed mesh: {len(got)} vertices in Blender; every 20th of meshret's "
              f"({len(want)}) at frames {', '.join(expected_mesh)}: largest distance {worst_vertex:.5f} cm = "
              f"{worst_vertex / expected['height']:.2e} of the height")
        worst_all = max(worst_all, worst_vertex / expected["height"])
ok = worst_all <= a.tolerance
print(f"blender check: {'OK' if ok else 'FAILED'}: largest difference {worst_all:.2e} of the height "
      f"(tolerance {a.tolerance:g})")
if not ok:
    raise SystemExit(1)
