# meshret's Blender add-on: retarget an action from one skinned armature to another with meshret
# (geometry-aware: contacts kept, no arms in the body), from a panel in the 3D view.
#
# Install: Edit > Preferences > Add-ons > Install..., pick this file, tick "Animation: meshret
# retarget", and set the path of the `meshret` program in the add-on's preferences (default:
# `meshret` on the PATH). The panel is in the 3D view's sidebar (N), tab "meshret".
#
# What "Retarget" does:
#   1. exports the source armature with its meshes (at rest) and the chosen action, and the target
#      armature with its meshes, through Blender's own glTF exporter, into a work folder;
#   2. runs `meshret retarget --source SOURCE.glb --target TARGET.glb --motion MOTION.glb
#      --out RESULT.bvh` with the chosen method and refinement steps, showing its progress;
#   3. imports RESULT.bvh and moves its motion onto the target armature as a new action named
#      after the source action ("Walk" -> "Walk on Target"): per frame and bone, the rotation
#      (and the root's translation) each joint makes from its rest, in world space, so that the
#      target's own bone rolls do not matter; the imported armature is then removed.
# When meshret fails, its error text is shown in Blender's UI and nothing is changed.
#
# tests/blender/test_addon.py runs the operator headless in a ctest.

import os
import subprocess
import tempfile

import bpy
from mathutils import Matrix

bl_info = {
    "name": "meshret retarget",
    "author": "meshret",
    "version": (1, 0, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > meshret",
    "description": "Geometry-aware motion retargeting with meshret: contacts kept, no penetration",
    "category": "Animation",
}


def is_armature(_, obj):
    return obj.type == "ARMATURE"


class MeshretPreferences(bpy.types.AddonPreferences):
    bl_idname = __name__
    meshret_path: bpy.props.StringProperty(
        name="meshret program", subtype="FILE_PATH", default="meshret",
        description="The meshret binary (build/bin/meshret), or 'meshret' to find it on the PATH")

    def draw(self, _context):
        self.layout.prop(self, "meshret_path")


class MeshretSettings(bpy.types.PropertyGroup):
    source: bpy.props.PointerProperty(name="Source", type=bpy.types.Object, poll=is_armature,
                                      description="The armature that performs the action (with its meshes)")
    target: bpy.props.PointerProperty(name="Target", type=bpy.types.Object, poll=is_armature,
                                      description="The armature to receive the action (with its meshes)")
    action: bpy.props.PointerProperty(name="Action", type=bpy.types.Action, description="The source's action")
    method: bpy.props.EnumProperty(
        name="Method", default="copy",
        items=[("model", "Model", "meshret's trained network (needs the shipped or a given model)"),
               ("copy", "Copy", "rotations copied, then refined")])
    refine: bpy.props.IntProperty(name="Refinement steps", default=20, min=0, max=200,
                                  description="Adam steps per window that keep contacts and remove penetration")
    model: bpy.props.StringProperty(name="Model", subtype="FILE_PATH", default="",
                                    description="A checkpoint for the model method (empty: the shipped one)")
    work_dir: bpy.props.StringProperty(name="Work folder", subtype="DIR_PATH", default="",
                                       description="Where the exported and retargeted files go (empty: a temporary folder)")


def meshret_program(context):
    addon = context.preferences.addons.get(__name__)
    path = addon.preferences.meshret_path if addon else "meshret"
    return bpy.path.abspath(path) if os.sep in path else path


def export_glb(path, armature, action=None):
    """The armature and the meshes it deforms as .glb; with an action, that action alone."""
    bpy.ops.object.select_all(action="DESELECT")
    armature.select_set(True)
    for obj in bpy.data.objects:
        if obj.type == "MESH" and (obj.parent == armature or
                                   any(m.type == "ARMATURE" and m.object == armature for m in obj.modifiers)):
            obj.select_set(True)
    saved = armature.animation_data.action if armature.animation_data else None
    if action is not None:
        armature.animation_data_create().action = action
    elif armature.animation_data:
        armature.animation_data.action = None
    try:
        kwargs = dict(filepath=path, export_format="GLB", use_selection=True, export_animations=action is not None)
        if action is not None:
            kwargs.update(export_frame_range=False, export_nla_strips=False, export_force_sampling=True)
        bpy.ops.export_scene.gltf(**kwargs)
    finally:
        if armature.animation_data:
            armature.animation_data.action = saved


def run_meshret(context, settings, work):
    """Runs meshret retarget; returns (result.bvh, None) or (None, its error text)."""
    source, target, motion = (os.path.join(work, n) for n in ("source.glb", "target.glb", "motion.glb"))
    export_glb(source, settings.source)
    export_glb(motion, settings.source, settings.action)
    export_glb(target, settings.target)
    result = os.path.join(work, "result.bvh")
    command = [meshret_program(context), "retarget", "--method", settings.method, "--refine", str(settings.refine),
               "--source", source, "--target", target, "--motion", motion, "--out", result]
    if settings.method == "model" and settings.model:
        command += ["--model", bpy.path.abspath(settings.model)]
    window = context.window_manager
    window.progress_begin(0, 100)
    try:
        process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    except OSError as e:
        window.progress_end()
        return None, f"cannot run {command[0]}: {e} (set the meshret program in the add-on's preferences)"
    lines = []
    for line in process.stdout:  # meshret's progress bar: "done/total frames ..."
        lines.append(line.rstrip())
        head = line.split()[0] if line.split() else ""
        if "/" in head and head.replace("/", "").isdigit():
            done, total = (int(x) for x in head.split("/"))
            window.progress_update(100 * done // max(total, 1))
    window.progress_end()
    if process.wait() != 0:
        errors = [ln for ln in lines if ln.startswith("meshret")] or lines[-3:]
        return None, "; ".join(errors) or f"meshret exited with {process.returncode}"
    return result, None


def world_rest(armature, name):
    return armature.matrix_world @ armature.data.bones[name].matrix_local


def bake_onto(target, imported, action_name, frames):
    """Each imported joint's world motion from its rest, applied to the target bone of that name."""
    names = [b.name for b in target.data.bones if b.name in imported.pose.bones]
    if not names:
        raise RuntimeError("the result's joints have none of the target's bone names")
    target.animation_data_create()
    action = bpy.data.actions.new(action_name)
    target.animation_data.action = action
    scene = bpy.context.scene
    rest_imported = {n: world_rest(imported, n) for n in names}
    rest_target = {n: world_rest(target, n) for n in names}
    for frame in frames:
        scene.frame_set(frame)
        world = {}
        for bone in target.data.bones:  # parents before children
            if bone.name not in rest_imported:
                continue
            posed = imported.matrix_world @ imported.pose.bones[bone.name].matrix
            delta = posed @ rest_imported[bone.name].inverted()
            world[bone.name] = delta @ rest_target[bone.name]
        for bone in target.data.bones:
            if bone.name not in world:
                continue
            pose_bone = target.pose.bones[bone.name]
            local = target.matrix_world.inverted() @ world[bone.name]  # armature space
            parent = bone.parent
            if parent is not None and parent.name in world:
                parent_pose = target.matrix_world.inverted() @ world[parent.name]
                rest_offset = parent.matrix_local.inverted() @ bone.matrix_local
                basis = rest_offset.inverted() @ parent_pose.inverted() @ local
            else:
                basis = bone.matrix_local.inverted() @ local
            pose_bone.matrix_basis = basis
            rotation = "rotation_quaternion" if pose_bone.rotation_mode == "QUATERNION" else "rotation_euler"
            pose_bone.keyframe_insert(rotation, frame=frame, group=bone.name)
            if parent is None or parent.name not in world:
                pose_bone.keyframe_insert("location", frame=frame, group=bone.name)
    return action


class MESHRET_OT_retarget(bpy.types.Operator):
    bl_idname = "meshret.retarget"
    bl_label = "Retarget"
    bl_description = "Retarget the source's action onto the target with meshret, as a new action"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = context.scene.meshret
        if not (s.source and s.target and s.action):
            self.report({"ERROR"}, "meshret: choose a source armature, a target armature and an action")
            return {"CANCELLED"}
        work = bpy.path.abspath(s.work_dir) if s.work_dir else tempfile.mkdtemp(prefix="meshret_")
        os.makedirs(work, exist_ok=True)
        previous_frame = context.scene.frame_current
        result, error = run_meshret(context, s, work)
        if error:
            self.report({"ERROR"}, f"meshret: {error}")
            return {"CANCELLED"}
        before = set(bpy.data.objects)
        bpy.ops.import_anim.bvh(filepath=result, frame_start=1, update_scene_fps=False, update_scene_duration=False,
                                rotate_mode="NATIVE")
        imported = next(o for o in bpy.data.objects if o not in before and o.type == "ARMATURE")
        # The BVH is in the target file's units; scale it onto the target's rest (hips to head).
        try:
            names = [b.name for b in s.target.data.bones if b.name in imported.data.bones]
            top = max(names, key=lambda n: world_rest(s.target, n).translation.z)
            low = min(names, key=lambda n: world_rest(s.target, n).translation.z)
            want = (world_rest(s.target, top).translation - world_rest(s.target, low).translation).length
            got = (world_rest(imported, top).translation - world_rest(imported, low).translation).length
            imported.scale *= want / got
            context.view_layer.update()
            first, last = (int(round(f)) for f in imported.animation_data.action.frame_range)
            name = f"{s.action.name} on {s.target.name}"
            action = bake_onto(s.target, imported, name, range(first, last + 1))
        except Exception as e:  # noqa: BLE001 - shown to the user, nothing half-made is left
            self.report({"ERROR"}, f"meshret: the result could not be moved onto {s.target.name}: {e}")
            return {"CANCELLED"}
        finally:
            imported_action = imported.animation_data.action if imported.animation_data else None
            bpy.data.objects.remove(imported, do_unlink=True)
            if imported_action:
                bpy.data.actions.remove(imported_action)
            context.scene.frame_set(previous_frame)
        self.report({"INFO"}, f"meshret: action '{action.name}' on {s.target.name}, frames {first}-{last} "
                              f"(files in {work})")
        return {"FINISHED"}


class MESHRET_PT_panel(bpy.types.Panel):
    bl_label = "meshret retarget"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "meshret"

    def draw(self, context):
        s = context.scene.meshret
        layout = self.layout
        layout.prop(s, "source")
        layout.prop(s, "target")
        layout.prop(s, "action")
        layout.prop(s, "method")
        if s.method == "model":
            layout.prop(s, "model")
        layout.prop(s, "refine")
        layout.prop(s, "work_dir")
        layout.operator(MESHRET_OT_retarget.bl_idname, icon="ARMATURE_DATA")


classes = (MeshretPreferences, MeshretSettings, MESHRET_OT_retarget, MESHRET_PT_panel)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.meshret = bpy.props.PointerProperty(type=MeshretSettings)


def unregister():
    del bpy.types.Scene.meshret
    for c in reversed(classes):
        bpy.utils.unregister_class(c)


if __name__ == "__main__":
    register()
