// OpenVDB output (docs/export.md, "VDB"): the one C++ unit of libsnow, built
// only when OpenVDB is found, as the module libsnow_vdb.so that libsnow loads
// on the first .vdb export (export_vdb.c; why: export_vdb_module.h). The C
// core stays C99; no exception leaves this file.
//
// Why here and not in Python: snowtool and the Python bindings call the same
// library function, and pyopenvdb is not on PyPI for the venv's Python.
//
// Grids: "density" (the renderer's band density at the voxel centres, 0..1)
// and "temperature" (C, where the density is > 0), both FloatGrid, class
// fog volume, index (x, y, z) = voxel (x, y, z); the transform maps index
// space to scene metres: world = origin + (index + 0.5) * voxel_size (VDB
// puts values at the index points, libsnow at the voxel centres).
#include <cstdio>
#include <exception>
#include <string>

// The library builds with hidden visibility; OpenVDB's templates must keep
// theirs (its grid registry compares types across the shared-library
// boundary, and openvdb::initialize() crashes otherwise).
#if defined(__GNUC__)
#pragma GCC visibility push(default)
#endif
#include <openvdb/openvdb.h>
#if defined(__GNUC__)
#pragma GCC visibility pop
#endif

extern "C" {
#include "export_vdb_module.h"
}

namespace {

// Sparse: only voxels with density > 0 become active.
openvdb::FloatGrid::Ptr make_grid(const char *name, int nx, int ny, int nz, const float *values, const float *mask,
                                  int y_up, const openvdb::math::Transform::Ptr &xf)
{
    openvdb::FloatGrid::Ptr g = openvdb::FloatGrid::create(0.0f);
    g->setName(name);
    g->setTransform(xf);
    g->setGridClass(openvdb::GRID_FOG_VOLUME);
    openvdb::FloatGrid::Accessor acc = g->getAccessor();
    for (int z = 0; z < nz; ++z)
        for (int y = 0; y < ny; ++y)
            for (int x = 0; x < nx; ++x) {
                size_t i = (static_cast<size_t>(z) * ny + y) * nx + x;
                if (!(mask[i] > 0.0f)) continue;
                // y up: scene (x, y, z) -> (x, z, -y); index -y - 1 keeps the cell.
                openvdb::Coord c = y_up ? openvdb::Coord(x, z, -y - 1) : openvdb::Coord(x, y, z);
                acc.setValue(c, values[i]);
            }
    return g;
}

} // namespace

// The module's one entry point (the library is built with hidden visibility).
extern "C" __attribute__((visibility("default"))) int snow_vdb_module_write(const snow_vdb_request *r, char *message,
                                                                          size_t size)
{
    try {
        openvdb::initialize();
        openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(r->voxel_size);
        openvdb::Vec3d o(r->origin[0], r->origin[1], r->origin[2]);
        if (r->y_up) o = openvdb::Vec3d(r->origin[0], r->origin[2], -r->origin[1]);
        xf->postTranslate(o + openvdb::Vec3d(0.5 * r->voxel_size));
        openvdb::GridPtrVec grids;
        grids.push_back(make_grid("density", r->nx, r->ny, r->nz, r->density, r->density, r->y_up, xf));
        if (r->temperature != nullptr)
            grids.push_back(make_grid("temperature", r->nx, r->ny, r->nz, r->temperature, r->density, r->y_up, xf));
        openvdb::MetaMap meta;
        meta.insertMeta("creator", openvdb::StringMetadata(r->creator));
        meta.insertMeta("up_axis", openvdb::StringMetadata(r->y_up ? "y" : "z"));
        openvdb::io::File file(r->path);
        file.write(grids, meta);
        file.close();
        return 0;
    } catch (const std::exception &e) {
        std::snprintf(message, size, "%s", e.what());
    } catch (...) {
        std::snprintf(message, size, "unknown OpenVDB failure");
    }
    return -1;
}
