# What the scripts that run inside Debian's Blender 3.4 share (tools/blender_check.py,
# tools/blender_panel_picture.py, tests/blender/test_addon.py): its two bugs with Debian's Python
# 3.11 and NumPy 1.24 worked around (the BVH importer opens files with mode "rU", which Python 3.11
# refuses; the glTF importer uses np.bool, which NumPy 1.24 removed), and a character imported
# from a .glb. Import it before bpy: `sys.path.insert(0, TOOLS); import blender_scene`.
import builtins

import numpy

_open = builtins.open
builtins.open = lambda file, mode="r", *a, **k: _open(file, mode.replace("U", ""), *a, **k)
if "bool" not in numpy.__dict__:
    numpy.bool = bool

import bpy  # noqa: E402


def import_character(path, name):
    """The armature of a skinned .glb (its meshes come along), renamed `name`."""
    before = set(bpy.data.objects)
    bpy.ops.import_scene.gltf(filepath=path)
    armature = next(o for o in bpy.data.objects if o not in before and o.type == "ARMATURE")
    armature.name = name
    return armature
