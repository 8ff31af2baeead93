# Makes Mixamo-like binary FBX files with Blender from a meshret character (R2ET-style .npz) and a
# BVH clip, to check the FBX loaders by hand on files from another writer than assimp. Blender is
# never needed to build or test meshret; this is a tool for people who have it.
#
#   blender -b --python tools/blender_mixamo_fbx.py -- CHARACTER.npz OUT_DIR
#
# Writes OUT_DIR/NAME.fbx (the skinned character on 'mixamorig:' bones, with a 6-frame take of
# random poses), OUT_DIR/NAME_take.bvh (the same take through Blender's BVH exporter, to compare
# the FBX motion path with the BVH path) and OUT_DIR/NAME_noskin.fbx (the take on the skeleton
# without the mesh, as Mixamo's "without skin" downloads). Blender works in metres with Z up; its FBX
# exporter writes Y up with UnitScaleFactor 100 and an "Armature" node, as real Blender exports.
import math
import random
import sys

import bpy
import numpy as np
from mathutils import Quaternion, Vector

args = sys.argv[sys.argv.index("--") + 1:]
npz_path, out_dir = args
name = npz_path.rsplit("/", 1)[-1].rsplit(".", 1)[0]

d = np.load(npz_path)
offsets = d["skeleton"]                       # 22 x 3, cm, Y up, parent-relative
verts = d["rest_vertices"] + offsets[0]       # relative to the hips in the file
faces = d["rest_faces"]
weights = d["skinning_weights"]
names = [str(n) for n in d["joint_names"]]
parents = [-1, 0, 1, 2, 3, 4, 0, 6, 7, 8, 0, 10, 11, 12, 3, 14, 15, 16, 3, 18, 19, 20]


def to_blender(p):  # cm, Y up, facing +Z -> m, Z up, facing -Y
    return Vector((p[0] * 0.01, -p[2] * 0.01, p[1] * 0.01))


bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = 30
world = [None] * 22
for j in range(22):
    world[j] = Vector(offsets[j]) + (world[parents[j]] if parents[j] >= 0 else Vector((0, 0, 0)))

arm_data = bpy.data.armatures.new("Armature")
arm = bpy.data.objects.new("Armature", arm_data)
scene.collection.objects.link(arm)
bpy.context.view_layer.objects.active = arm
bpy.ops.object.mode_set(mode="EDIT")
bones = []
children = {j: [c for c in range(22) if parents[c] == j] for j in range(22)}
for j in range(22):
    b = arm_data.edit_bones.new("mixamorig:" + names[j])
    b.head = to_blender(world[j])
    kids = children[j]
    if kids:
        c = 4 if j == 3 else kids[0]  # Spine2 points at the Neck
        b.tail = to_blender(world[c])
    else:
        d_ = to_blender(world[j]) - to_blender(world[parents[j]])
        b.tail = b.head + d_.normalized() * 0.08
    if (b.tail - b.head).length < 1e-4:
        b.tail = b.head + Vector((0, 0, 0.05))
    if parents[j] >= 0:
        b.parent = bones[parents[j]]
    bones.append(b)
bpy.ops.object.mode_set(mode="OBJECT")

mesh = bpy.data.meshes.new(name)
mesh.from_pydata([to_blender(v) for v in verts], [], [tuple(int(i) for i in f) for f in faces])
mesh.update()
body = bpy.data.objects.new(name, mesh)
scene.collection.objects.link(body)
for j in range(22):
    g = body.vertex_groups.new(name="mixamorig:" + names[j])
    for v in np.nonzero(weights[:, j] > 0)[0]:
        g.add([int(v)], float(weights[v, j]), "REPLACE")
body.parent = arm
mod = body.modifiers.new("Armature", "ARMATURE")
mod.object = arm

# A take of random poses: every bone, frames 1..6, the hips also moving.
random.seed(7)
scene.frame_start, scene.frame_end = 1, 6
bpy.context.view_layer.objects.active = arm
bpy.ops.object.mode_set(mode="POSE")
for f in range(1, 7):
    for pb in arm.pose.bones:
        pb.rotation_mode = "QUATERNION"
        axis = Vector((random.gauss(0, 1), random.gauss(0, 1), random.gauss(0, 1))).normalized()
        pb.rotation_quaternion = Quaternion(axis, random.gauss(0, 0.4))
        pb.keyframe_insert("rotation_quaternion", frame=f)
    hips = arm.pose.bones["mixamorig:Hips"]
    hips.location = Vector((0.02 * f, 0.01 * f, -0.01 * f))
    hips.keyframe_insert("location", frame=f)
bpy.ops.object.mode_set(mode="OBJECT")

bpy.ops.export_scene.fbx(filepath=f"{out_dir}/{name}.fbx", bake_anim=True, add_leaf_bones=True)
bpy.ops.object.select_all(action="DESELECT")
arm.select_set(True)
bpy.context.view_layer.objects.active = arm
bpy.ops.export_anim.bvh(filepath=f"{out_dir}/{name}_take.bvh", frame_start=1, frame_end=6)

# The same take on the skeleton alone, as Mixamo's "without skin" downloads. (Blender 3.4's BVH
# importer fails under Python 3.11, "invalid mode: 'rU'", so the BVH clip is not imported here.)
bpy.ops.export_scene.fbx(filepath=f"{out_dir}/{name}_noskin.fbx", bake_anim=True, add_leaf_bones=True,
                         object_types={"ARMATURE"})
print("wrote", f"{out_dir}/{name}.fbx", f"{out_dir}/{name}_take.bvh", f"{out_dir}/{name}_noskin.fbx")
