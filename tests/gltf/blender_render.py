# Renders one frame of a marionette .glb as Blender imports it (the picture in docs/gltf.md):
#
#   blender -b --factory-startup --python-exit-code 1 --python tests/gltf/blender_render.py -- \
#       out/demo-export/demo.glb 30 12 docs/gltf/demo_blender.png
#
# Arguments: the file, the export's frame rate, the output frame to show, the PNG to write.
# Cycles on the CPU, so no display or GPU is needed.
import math
import sys

# Blender 3.4's importer uses numpy.bool, which Debian 12's numpy 1.24 no longer has.
import numpy

numpy.bool = bool

import bpy
from mathutils import Vector

args = sys.argv[sys.argv.index("--") + 1:]
path, fps, frame, png = args[0], int(args[1]), int(args[2]), args[3]

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = fps
bpy.ops.import_scene.gltf(filepath=path)
scene.frame_set(frame)

mesh = next(o for o in scene.objects if o.type == "MESH")
armature = next(o for o in scene.objects if o.type == "ARMATURE")
depsgraph = bpy.context.evaluated_depsgraph_get()
evaluated = mesh.evaluated_get(depsgraph)
points = [evaluated.matrix_world @ v.co for v in evaluated.to_mesh().vertices]
low = Vector([min(p[i] for p in points) for i in range(3)])
high = Vector([max(p[i] for p in points) for i in range(3)])
evaluated.to_mesh_clear()
centre, size = (low + high) / 2, (high - low).length

# Clay on a light floor. Blender never renders the armature itself: the picture shows what
# the skin does.
clay = bpy.data.materials.new("clay")
clay.use_nodes = True
bsdf = clay.node_tree.nodes["Principled BSDF"]
bsdf.inputs["Base Color"].default_value = (0.75, 0.6, 0.5, 1.0)
bsdf.inputs["Roughness"].default_value = 0.6
mesh.data.materials.append(clay)

bpy.ops.mesh.primitive_plane_add(size=size * 6, location=(centre.x, centre.y, low.z))
floor = bpy.context.object
ground = bpy.data.materials.new("floor")
ground.use_nodes = True
ground.node_tree.nodes["Principled BSDF"].inputs["Base Color"].default_value = (0.8, 0.8, 0.82, 1.0)
floor.data.materials.append(ground)

world = bpy.data.worlds.new("sky")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.55, 0.6, 0.7, 1.0)
world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.4
scene.world = world

bpy.ops.object.light_add(type="SUN", rotation=(math.radians(50), 0.0, math.radians(35)))
bpy.context.object.data.energy = 2.0

# A three-quarter view from the front left, framing the whole body.
direction = Vector((0.8, -1.6, 0.6)).normalized()
bpy.ops.object.camera_add(location=centre + direction * size * 1.6)
camera = bpy.context.object
camera.rotation_euler = (-direction).to_track_quat("-Z", "Y").to_euler()
camera.data.lens = 50
scene.camera = camera

scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 64
# Debian builds Cycles without OpenImageDenoise.
scene.cycles.use_denoising = False
scene.render.resolution_x = 480
scene.render.resolution_y = 480
scene.render.filepath = png
bpy.ops.render.render(write_still=True)
print(f"blender render: {path} frame {frame} -> {png}")
