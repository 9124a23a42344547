# Imports a glTF character with Blender's bundled importer and writes, for every mesh object,
# its vertices as stored (the mesh data, undeformed) and the evaluated (skinned, posed) world
# positions at the given clip times, all in glTF axes. tests/gltf_import.rs compares them with
# marionette's CPU skin (docs/gltf.md, "Import": the check against Blender).
#
#   blender -b --factory-startup --python-exit-code 1 --python blender_import_check.py -- \
#       FILE.glb OUT.json ANIMATION TIME [TIME ...] [-- ANIMATION TIME ...]
#
# Blender is an independent implementation: its importer builds an armature, bone rests and
# actions of its own from the file, so agreement checks marionette's node, skin and
# interpolation maths end to end.
import json
import sys

# Blender 3.4's importer uses numpy.bool, which Debian 12's numpy 1.24 no longer has.
import numpy

numpy.bool = bool

import bpy

args = sys.argv[sys.argv.index("--") + 1:]
path, out = args[0], args[1]
requests = []
rest = args[2:]
while rest:
    name, times = rest[0], []
    rest = rest[1:]
    while rest and rest[0] != "+":
        times.append(float(rest[0]))
        rest = rest[1:]
    rest = rest[1:]
    requests.append((name, times))

FPS = 24
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.context.scene.render.fps = FPS
bpy.ops.import_scene.gltf(filepath=path)


def to_gltf(v):
    # glTF is +Y up, Blender +Z up: the importer maps (x, y, z) to (x, -z, y).
    return [v[0], v[2], -v[1]]


def play(animation):
    """Makes `animation` the active action of every object it animates (the importer keeps
    one NLA track per glTF animation, named after it)."""
    found = False
    for obj in bpy.context.scene.objects:
        ad = obj.animation_data
        if ad is None:
            continue
        for track in ad.nla_tracks:
            track.mute = True
            for strip in track.strips:
                if track.name == animation or strip.name == animation:
                    ad.action = strip.action
                    found = True
    assert found, f"no NLA track named {animation}"


def stored(obj):
    """The vertices in the armatures' rest position, in the world (Blender's own rest, which
    the importer chooses; written for inspection, not compared)."""
    armatures = [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]
    for a in armatures:
        a.data.pose_position = "REST"
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    data = evaluated.to_mesh()
    points = [to_gltf(evaluated.matrix_world @ v.co) for v in data.vertices]
    evaluated.to_mesh_clear()
    for a in armatures:
        a.data.pose_position = "POSE"
    return points


meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
result = {"objects": [], "fps": FPS}
for obj in meshes:
    result["objects"].append({"name": obj.name, "stored": stored(obj), "posed": {}})
for animation, times in requests:
    play(animation)
    for t in times:
        frame = t * FPS
        whole = int(frame)
        bpy.context.scene.frame_set(whole, subframe=frame - whole)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        for obj, record in zip(meshes, result["objects"]):
            evaluated = obj.evaluated_get(depsgraph)
            data = evaluated.to_mesh()
            world = evaluated.matrix_world
            record["posed"][f"{animation}@{t!r}"] = [to_gltf(world @ v.co) for v in data.vertices]
            evaluated.to_mesh_clear()
with open(out, "w") as f:
    json.dump(result, f)
print(f"blender import check: {len(meshes)} mesh objects, {sum(len(t) for _, t in requests)} times -> {out}")
