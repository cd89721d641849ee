// OpenVDB output (docs/export.md, "VDB"): the one C++ unit of libsnow, built
// only when OpenVDB is found. The C core stays C99 and calls this through
// export_write_vdb (export_internal.h); no exception leaves this file.
//
// Why here and not in Python: snowtool and the Python bindings call the same
// library function, and pyopenvdb is not on PyPI for the venv's Python.
//
// Grids: "density" (the renderer's band density at the voxel centres, 0..1)
// and "temperature" (C, where the density is > 0), both FloatGrid, class
// fog volume, index (x, y, z) = voxel (x, y, z); the transform maps index
// space to scene metres: world = origin + (index + 0.5) * voxel_size (VDB
// puts values at the index points, libsnow at the voxel centres).
#include <cerrno>
#include <cstdio>
#include <cstring>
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
#include "export_internal.h"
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

extern "C" snow_status export_write_vdb(const char *path, int nx, int ny, int nz, double voxel_size,
                                        const double origin[3], const float *density, const float *temperature,
                                        int y_up)
{
    char *tmp = nullptr;
    SNOW_FORWARD(export_temp_path(path, &tmp));
    std::string message;
    try {
        openvdb::initialize();
        openvdb::math::Transform::Ptr xf = openvdb::math::Transform::createLinearTransform(voxel_size);
        openvdb::Vec3d o(origin[0], origin[1], origin[2]);
        if (y_up) o = openvdb::Vec3d(origin[0], origin[2], -origin[1]);
        xf->postTranslate(o + openvdb::Vec3d(0.5 * voxel_size));
        openvdb::GridPtrVec grids;
        grids.push_back(make_grid("density", nx, ny, nz, density, density, y_up, xf));
        if (temperature != nullptr) grids.push_back(make_grid("temperature", nx, ny, nz, temperature, density, y_up, xf));
        openvdb::MetaMap meta;
        meta.insertMeta("creator", openvdb::StringMetadata(std::string("libsnow ") + snow_version()));
        meta.insertMeta("up_axis", openvdb::StringMetadata(y_up ? "y" : "z"));
        openvdb::io::File file(tmp);
        file.write(grids, meta);
        file.close();
    } catch (const std::exception &e) {
        message = e.what();
    } catch (...) {
        message = "unknown OpenVDB failure";
    }
    if (!message.empty()) {
        std::remove(tmp);
        std::free(tmp);
        return snow_fail(SNOW_ERR_IO, "export: OpenVDB could not write '%s': %s", path, message.c_str());
    }
    snow_status rc = export_publish(tmp, path);
    std::free(tmp);
    return rc;
}

extern "C" int snow_export_has_vdb(void) { return 1; }
