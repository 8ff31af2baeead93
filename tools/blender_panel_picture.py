# Runs inside Blender with its window (tools/blender_panel_picture.sh starts it under Xvfb): loads
# the add-on, imports two characters, fills the add-on's panel and saves a picture of the 3D view
# with the panel in its sidebar (docs/blender_panel.png).
#   ARGS (after --): ADDON.py SOURCE.glb TARGET.glb OUT.png
import importlib.util
import os
import sys


# Blender's bugs worked around and import_character (tools/blender_scene.py).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ""))
from blender_scene import import_character  # noqa: E402

import bpy  # noqa: E402
import mathutils  # noqa: E402

addon_path, source_path, target_path, out = sys.argv[sys.argv.index("--") + 1:]
spec = importlib.util.spec_from_file_location("meshret_retarget", addon_path)
addon = importlib.util.module_from_spec(spec)
sys.modules["meshret_retarget"] = addon
spec.loader.exec_module(addon)
addon.register()


def set_up():
    source = import_character(source_path, "Performer")
    target = import_character(target_path, "Receiver")
    target.location.x = 1.0
    s = bpy.context.scene.meshret
    s.source, s.target, s.action = source, target, source.animation_data.action
    s.action.name = "Clip"
    # Only the meshret tab in the sidebar: the Python-defined tabs are unregistered, and with no
    # active object the "Item" tab has nothing to show.
    for panel in list(bpy.types.Panel.__subclasses__()):
        if getattr(panel, "bl_space_type", "") == "VIEW_3D" and getattr(panel, "bl_region_type", "") == "UI" \
                and getattr(panel, "bl_category", "") != "meshret":
            try:
                bpy.utils.unregister_class(panel)
            except RuntimeError:
                pass
    for o in bpy.data.objects:
        o.select_set(False)
    bpy.context.view_layer.objects.active = None
    for area in bpy.context.screen.areas:
        if area.type == "VIEW_3D":
            area.spaces[0].show_region_ui = True
            view = area.spaces[0].region_3d
            view.view_location = (0.5, 0, 0.85)
            view.view_distance = 3.6
            view.view_rotation = mathutils.Euler((1.35, 0, 0.35)).to_quaternion()
    bpy.app.timers.register(shoot, first_interval=2.0)


def shoot():
    for area in bpy.context.screen.areas:
        if area.type == "VIEW_3D":
            region = next(r for r in area.regions if r.type == "WINDOW")
            with bpy.context.temp_override(area=area, region=region):
                bpy.ops.screen.screenshot_area(filepath=out)
    bpy.ops.wm.quit_blender()


bpy.app.timers.register(set_up, first_interval=1.0)
