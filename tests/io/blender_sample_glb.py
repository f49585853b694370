# Run by tests/io/blender_import_test.cc inside Blender (blender -b --factory-startup --python ...):
# imports a .glb with Blender's own glTF importer, plays its animation to the requested times and
# writes the evaluated vertex positions back in glTF's frame and millimetres, so the test can
# compare them with facecap's deformation.
# Arguments after "--": GLB TIMES_FILE OUT_FILE [local]; TIMES_FILE holds one time (s) per line.
# With "local", positions are the mesh's own (shape keys applied, the node's animated head motion
# left out); without it, in the scene.
import sys

import bpy
import numpy

# Debian's Blender 3.4 glTF importer still uses numpy.bool, which Debian's numpy 1.24 no longer has.
if not hasattr(numpy, "bool"):
    numpy.bool = bool

args = sys.argv[sys.argv.index("--") + 1:]
glb, times_path, out_path = args[:3]
local = len(args) > 3 and args[3] == "local"
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=glb)
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
if len(meshes) != 1:
    raise SystemExit("expected one mesh object, found %d" % len(meshes))
obj = meshes[0]
keys = obj.data.shape_keys
if keys is None or keys.animation_data is None or keys.animation_data.action is None:
    raise SystemExit("the mesh has no animated shape keys")
fcurves = keys.animation_data.action.fcurves
first_frame = min(k.co.x for fc in fcurves for k in fc.keyframe_points)
scene = bpy.context.scene
fps = scene.render.fps / scene.render.fps_base
times = [float(line) for line in open(times_path) if line.strip()]
with open(out_path, "w") as out:
    out.write("vertices %d shape_keys %d fps %g first_frame %g\n" %
              (len(obj.data.vertices), len(keys.key_blocks) - 1, fps, first_frame))
    out.write("names %s\n" % ",".join(k.name for k in keys.key_blocks[1:]))
    for t in times:
        frame = first_frame + t * fps
        whole = int(frame // 1)
        scene.frame_set(whole, subframe=frame - whole)
        depsgraph = bpy.context.evaluated_depsgraph_get()
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        world = evaluated.matrix_world
        if local:
            world = world.Identity(4)
        out.write("time %r\n" % t)
        for v in mesh.vertices:
            p = world @ v.co  # Blender is Z-up; glTF is Y-up: (x, y, z)_gltf = (x, z, -y)_blender
            out.write("%.6f %.6f %.6f\n" % (p.x * 1000.0, p.z * 1000.0, -p.y * 1000.0))
        evaluated.to_mesh_clear()
