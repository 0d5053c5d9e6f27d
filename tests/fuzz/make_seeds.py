#!/usr/bin/env python3
"""Writes the small valid seed files of the fuzz targets (tests/fuzz/corpus/<target>/): a cube in
every shape format hopnav accepts, ASCII and binary where the format has both, and small files
for the other readers. Run once; the output is committed. The HDF5 targets mutate templates that
scripts/fuzz.sh writes with hopnav itself."""
import base64
import json
import os
import struct
import sys

out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus")

V = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
QUADS = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
TRIS = [t for q in QUADS for t in ((q[0], q[1], q[2]), (q[0], q[2], q[3]))]


def write(target, name, data):
    d = os.path.join(out, target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data.encode() if isinstance(data, str) else data)


def normal(t):
    a, b, c = (V[i] for i in t)
    u = [b[k] - a[k] for k in range(3)]
    w = [c[k] - a[k] for k in range(3)]
    n = (u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0])
    s = sum(x * x for x in n) ** 0.5
    return tuple(x / s for x in n)


# OBJ: triangles; quads with texture coordinates and normals; negative (relative) indices.
write("mesh_obj", "cube.obj", "".join(f"v {x} {y} {z}\n" for x, y, z in V) + "".join(f"f {a+1} {b+1} {c+1}\n" for a, b, c in TRIS))
write("mesh_obj", "quads_vt_vn.obj", "# cube\no cube\n" + "".join(f"v {x}.0 {y}.0 {z}.0\n" for x, y, z in V)
      + "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\ng faces\ns off\n"
      + "".join(f"f {q[0]+1}/1/1 {q[1]+1}/2/1 {q[2]+1}/3/1 {q[3]+1}/4/1\n" for q in QUADS))
write("mesh_obj", "relative.obj", "".join(f"v {x} {y} {z}\n" for x, y, z in V) + "".join(f"f {a-8} {b-8} {c-8}\n" for a, b, c in TRIS))

# PLY: ASCII, binary little- and big-endian, and one with extra properties and a quad.
head = "ply\nformat {}\ncomment seed\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n"
ascii = head.format("ascii 1.0", 12) + "".join(f"{x} {y} {z}\n" for x, y, z in V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in TRIS)
write("mesh_ply", "cube_ascii.ply", ascii)
for tag, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
    body = b"".join(struct.pack(e + "3f", *v) for v in V) + b"".join(struct.pack(e + "B3i", 3, *t) for t in TRIS)
    write("mesh_ply", f"cube_{tag}.ply", head.format(tag + " 1.0", 12).encode() + body)
extra = ("ply\nformat ascii 1.0\nelement vertex 8\nproperty double x\nproperty double y\nproperty double z\nproperty uchar red\n"
         "element face 6\nproperty list uchar uint vertex_index\nproperty list uchar float texcoord\nend_header\n"
         + "".join(f"{x} {y} {z} 200\n" for x, y, z in V) + "".join(f"4 {q[0]} {q[1]} {q[2]} {q[3]} 2 0.5 0.5\n" for q in QUADS))
write("mesh_ply", "quads_extra.ply", extra)

# STL: ASCII and binary.
stl = "solid cube\n" + "".join(
    "  facet normal {} {} {}\n    outer loop\n".format(*normal(t)) + "".join("      vertex {} {} {}\n".format(*V[i]) for i in t)
    + "    endloop\n  endfacet\n" for t in TRIS) + "endsolid cube\n"
write("mesh_stl", "cube_ascii.stl", stl)
write("mesh_stl", "cube_binary.stl", b"binary seed".ljust(80, b" ") + struct.pack("<I", len(TRIS))
      + b"".join(struct.pack("<12fH", *normal(t), *V[t[0]], *V[t[1]], *V[t[2]], 0) for t in TRIS))

# OFF: triangles; COFF with colours and quads.
write("mesh_off", "cube.off", "OFF\n8 12 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in V) + "".join(f"3 {a} {b} {c}\n" for a, b, c in TRIS))
write("mesh_off", "cube_colours.off", "COFF\n# quads\n8 6 12\n" + "".join(f"{x} {y} {z} 255 0 0 255\n" for x, y, z in V)
      + "".join(f"4 {q[0]} {q[1]} {q[2]} {q[3]}\n" for q in QUADS))

# glTF 2.0: the cube as an embedded base64 buffer (.gltf) and as a binary container (.glb).
positions = b"".join(struct.pack("<3f", *v) for v in V)
indices = b"".join(struct.pack("<3H", *t) for t in TRIS)
buffer = positions + indices


def gltf(uri):
    b = {"byteLength": len(buffer)}
    if uri:
        b["uri"] = uri
    return {
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "children": [1]}, {"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": 4}]}],
        "buffers": [b],
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": len(positions)},
                        {"buffer": 0, "byteOffset": len(positions), "byteLength": len(indices)}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-1, -1, -1], "max": [1, 1, 1]},
                      {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}],
    }


write("mesh_gltf", "cube.gltf", json.dumps(gltf("data:application/octet-stream;base64," + base64.b64encode(buffer).decode()), indent=1))
j = json.dumps(gltf(None)).encode()
j += b" " * (-len(j) % 4)
binary = buffer + b"\0" * (-len(buffer) % 4)
glb = struct.pack("<I", len(j)) + b"JSON" + j + struct.pack("<I", len(binary)) + b"BIN\0" + binary
write("mesh_glb", "cube.glb", b"glTF" + struct.pack("<II", 2, 12 + len(glb)) + glb)

# Field PLY (hopnav export --out F.ply): binary float x, y, z + fields, uchar/int triangles.
fhead = ("ply\nformat binary_little_endian 1.0\ncomment hopnav: body frame, metres\nelement vertex 8\nproperty float x\nproperty float y\n"
         "property float z\nproperty float value\nproperty float slope_deg\nelement face 12\nproperty list uchar int vertex_indices\nend_header\n")
write("field_ply", "cube_fields.ply", fhead.encode() + b"".join(struct.pack("<5f", *v, 0.5, 10.0) for v in V)
      + b"".join(struct.pack("<B3i", 3, *t) for t in TRIS))
write("field_ply", "cube_ascii.ply", ascii)

# Point clouds: PCD ASCII and binary, point-only PLY.
pts = [(x * 0.5, y * 0.25, z) for x, y, z in V]
pcd = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 8\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 8\nDATA {}\n"
write("point_cloud_pcd", "cube_ascii.pcd", pcd.format("ascii") + "".join(f"{x} {y} {z}\n" for x, y, z in pts))
write("point_cloud_pcd", "cube_binary.pcd", pcd.format("binary").encode() + b"".join(struct.pack("<3f", *p) for p in pts))
write("point_cloud_ply", "points.ply", "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
      + "".join(f"{x} {y} {z}\n" for x, y, z in pts))

# CSVs: gravity --points, render --paths (the output of hopnav simulate), evaluate --localization-map.
write("points_csv", "points.csv", "x,y,z\n0,0,1000\n1.5e2,-20,3.25\n")
write("paths_csv", "paths.csv", "run,t,x,y,z\n0,0,1,2,3\n0,10.5,1.5,2.5,3.5\n1,0,-1,-2,-3\n1,3,-1.5,-2,-3\n")
# evaluate --localization-map (a per-facet sigma).
write("localization_csv", "map.csv", "# sigma per facet [m]\nfacet,sigma_m\n0,2.5\n17,10\n999, 0.5\n")
