"""Blender as a real client of snowtool export (docs/export.md, "Checked in
Blender"). Run by tests/python/test_export_blender.py:

    blender -b --factory-startup --python render_check.py -- SNOW.glb SNOW.vdb OUT_DIR SIZE_M CENTRE_X,Y,Z

Imports the glTF (snow + objects) with Blender's own importer and the VDB
with its volume import, then renders two small Cycles frames with an
orthographic camera looking north (+y) at the grid's centre:
  OUT_DIR/mesh.png    the snow mesh (white) and the objects (near black), sun from the front
  OUT_DIR/volume.png  the VDB's density alone (white smoke on black)
and writes OUT_DIR/report.txt with the imported objects' world bounds, so
the test can check where Blender put them.
"""
import math
import sys

import bpy
import numpy

# Debian's Blender 3.4 glTF importer still uses numpy.bool, which Debian's
# numpy 1.24 removed: give it back the builtin it aliased.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

args = sys.argv[sys.argv.index("--") + 1:]
glb, vdb, out_dir, size = args[0], args[1], args[2], float(args[3])
centre = [float(c) for c in args[4].split(",")]
PIXELS = 128

bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
scene.cycles.device = "CPU"
scene.cycles.samples = 8
scene.cycles.use_denoising = False
scene.render.resolution_x = scene.render.resolution_y = PIXELS
scene.render.resolution_percentage = 100
scene.view_settings.view_transform = "Standard"
scene.render.image_settings.file_format = "PNG"
scene.render.image_settings.color_mode = "RGB"
scene.render.film_transparent = False
world = bpy.data.worlds.new("world")
world.use_nodes = True
world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
scene.world = world

bpy.ops.import_scene.gltf(filepath=glb)
meshes = {o.name: o for o in scene.objects if o.type == "MESH"}
assert "snow" in meshes and "objects" in meshes, sorted(meshes)


def material(name, rgb):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    bsdf = m.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = 1.0
    bsdf.inputs["Specular"].default_value = 0.0
    return m


meshes["snow"].data.materials.clear()
meshes["snow"].data.materials.append(material("snow_white", (0.9, 0.9, 0.9)))
meshes["objects"].data.materials.clear()
meshes["objects"].data.materials.append(material("stone_black", (0.01, 0.01, 0.01)))

# Sun from the camera's side and above: every face the camera sees is lit.
sun_data = bpy.data.lights.new("sun", "SUN")
sun_data.energy = 4.0
sun = bpy.data.objects.new("sun", sun_data)
sun.rotation_euler = (math.radians(50), 0.0, 0.0)  # travels toward +y and down
scene.collection.objects.link(sun)
fill_data = bpy.data.lights.new("fill", "SUN")
fill_data.energy = 1.0
fill = bpy.data.objects.new("fill", fill_data)
fill.rotation_euler = (math.radians(90), 0.0, 0.0)  # travels toward +y
scene.collection.objects.link(fill)

cam_data = bpy.data.cameras.new("camera")
cam_data.type = "ORTHO"
cam_data.ortho_scale = size
cam = bpy.data.objects.new("camera", cam_data)
cam.location = (centre[0], centre[1] - 3 * size, centre[2])
cam.rotation_euler = (math.radians(90), 0.0, 0.0)  # looking along +y, z up
cam_data.clip_end = 10 * size
scene.collection.objects.link(cam)
scene.camera = cam

bpy.ops.object.volume_import(filepath=vdb, align="WORLD", location=(0.0, 0.0, 0.0))
volume = bpy.context.active_object
assert volume.type == "VOLUME", volume.type
grids = volume.data.grids
grids.load()
grid_names = sorted(g.name for g in grids)
smoke = bpy.data.materials.new("smoke")
smoke.use_nodes = True
nodes = smoke.node_tree.nodes
for node in [n for n in nodes if n.type == "BSDF_PRINCIPLED"]:
    nodes.remove(node)
output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
pv = nodes.new("ShaderNodeVolumePrincipled")
pv.inputs["Density Attribute"].default_value = "density"
pv.inputs["Density"].default_value = 40.0
pv.inputs["Color"].default_value = (1.0, 1.0, 1.0, 1.0)
smoke.node_tree.links.new(pv.outputs["Volume"], output.inputs["Volume"])
volume.data.materials.append(smoke)

depsgraph = bpy.context.evaluated_depsgraph_get()


def world_bounds(obj):
    ev = obj.evaluated_get(depsgraph)
    pts = [ev.matrix_world @ __import__("mathutils").Vector(c) for c in ev.bound_box]
    return [min(p[i] for p in pts) for i in range(3)] + [max(p[i] for p in pts) for i in range(3)]


with open(f"{out_dir}/report.txt", "w") as f:
    for name, obj in (("snow", meshes["snow"]), ("objects", meshes["objects"]), ("volume", volume)):
        f.write(name + " " + " ".join(f"{v:.6f}" for v in world_bounds(obj)) + "\n")
    f.write("grids " + " ".join(grid_names) + "\n")
    f.write(f"snow_faces {len(meshes['snow'].data.polygons)}\n")

volume.hide_render = True
scene.render.filepath = f"{out_dir}/mesh.png"
bpy.ops.render.render(write_still=True)

volume.hide_render = False
for obj in meshes.values():
    obj.hide_render = True
scene.render.filepath = f"{out_dir}/volume.png"
bpy.ops.render.render(write_still=True)
