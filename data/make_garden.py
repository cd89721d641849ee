"""Writes data/garden.glb: a small Japanese garden (a stone lantern, a bench,
a torii gate) for `snowtool scene --mesh` and the main job (dev.sh).

Each piece is its own mesh placed by a node transform (so the import's
transforms are exercised); the file is y-up like every glTF (the scene is
modelled z-up in metres and turned once). Ground comes from the importer's
slab. Re-run to regenerate: python data/make_garden.py [OUT.glb]
"""
import sys

import numpy as np
import trimesh
from trimesh import creation, transformations as tf


def at(x, y, z):
    return tf.translation_matrix((x, y, z))


def lantern():
    """A kasuga-doro about 1.1 m high, its parts stacked from z = 0."""
    parts = [
        (creation.cylinder(0.26, 0.12, sections=48), 0.06),            # kiso: base
        (creation.cylinder(0.08, 0.42, sections=32), 0.12 + 0.21),     # sao: shaft
        (creation.cylinder(0.20, 0.08, sections=6), 0.54 + 0.04),      # chudai: hexagonal platform
        (creation.box((0.26, 0.26, 0.22)), 0.62 + 0.11),               # hibukuro: fire box
        (creation.cylinder(0.42, 0.04, sections=6), 0.84 + 0.02),      # kasa: roof slab
        (creation.cone(0.40, 0.18, sections=6), 0.88),                 # kasa: roof
        (creation.icosphere(3, radius=0.07), 1.09),                    # hoju: finial
    ]
    return trimesh.util.concatenate([m.apply_transform(at(0, 0, z)) or m for m, z in parts])


def bench():
    """A garden bench 1.2 m long: a slab seat on two stone legs."""
    seat = creation.box((1.2, 0.40, 0.07)).apply_transform(at(0, 0, 0.445))
    legs = [creation.box((0.12, 0.34, 0.41)).apply_transform(at(x, 0, 0.205)) for x in (-0.45, 0.45)]
    return trimesh.util.concatenate([seat] + legs)


def torii():
    """A torii 1.7 m high: two posts, the kasagi on top and the nuki below it."""
    posts = [creation.cylinder(0.075, 1.55, sections=32).apply_transform(at(x, 0, 0.775)) for x in (-0.6, 0.6)]
    kasagi = creation.box((1.75, 0.18, 0.12)).apply_transform(at(0, 0, 1.61))
    nuki = creation.box((1.45, 0.10, 0.10)).apply_transform(at(0, 0, 1.32))
    return trimesh.util.concatenate(posts + [kasagi, nuki])


def main(out):
    z_to_y = tf.rotation_matrix(-np.pi / 2, (1, 0, 0))  # scene (x, y, z) -> glTF (x, z, -y)
    scene = trimesh.Scene()
    scene.add_geometry(lantern(), node_name="lantern", transform=z_to_y @ at(0.0, 0.0, 0.0))
    scene.add_geometry(bench(), node_name="bench", transform=z_to_y @ at(1.1, -0.5, 0.0) @ tf.rotation_matrix(0.3, (0, 0, 1)))
    scene.add_geometry(torii(), node_name="torii", transform=z_to_y @ at(-0.2, 1.1, 0.0))
    scene.export(out)
    print(f"{out}: {sum(len(g.faces) for g in scene.geometry.values())} triangles")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "data/garden.glb")
