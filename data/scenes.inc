/* The built-in scenes as solid primitives (read by libsnow/scene_builtin.c).
 *
 * Units: fractions of the grid's edge L = size * voxel_size. x and y are
 * absolute (0.5 = the grid centre); z is measured from the top of the
 * ground slab, which is GROUND_FRACTION of L thick (at least one voxel).
 *
 * PART(scene, shape, material, a, b, c, d, e, f, g, h)
 *   BOX:     lo = (a, b, c), hi = (d, e, f)
 *   FRUSTUM: base centre (a, b, c), r_bottom d, r_top e, height f
 *   SPHERE:  centre (a, b, c), radius d
 *   h: VOXELS_ONLY (painted, not in the surface: carved shapes), SURFACE_ONLY
 *   (tessellated into /surface, not painted: the same volume said without
 *   carving), 0 both. Parts of material SNOW_AIR are never tessellated.
 */

/* A square post, 0.30 L wide (30 voxels = Ka on the thesis's 100^3 grid),
 * its top at half the grid height. */
PART("post", BOX, SNOW_OBJECT, 0.35, 0.35, 0.00, 0.65, 0.65, 0.46, 0, 0)

/* A Japanese stone lantern (kasuga-doro; thesis Fig. 7 and Fig. 12): its
 * roof is 0.4 L across, 2.35x the fire box, so the eaves overhang. */
PART("lantern", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.00, 0.130, 0.115, 0.06, 0, 0) /* kiso: base */
PART("lantern", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.06, 0.050, 0.050, 0.24, 0, 0) /* sao: shaft */
PART("lantern", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.30, 0.070, 0.130, 0.06, 0, 0) /* chudai: platform */
PART("lantern", BOX, SNOW_OBJECT, 0.4175, 0.4175, 0.36, 0.5825, 0.5825, 0.50, 0, VOXELS_ONLY) /* hibukuro: fire box */
PART("lantern", BOX, SNOW_AIR, 0.39, 0.46, 0.40, 0.61, 0.54, 0.47, 0, 0)        /* its windows, E-W */
PART("lantern", BOX, SNOW_AIR, 0.46, 0.39, 0.40, 0.54, 0.61, 0.47, 0, 0)        /* and N-S */
/* The windowed fire box's surface: sill and lintel slabs and four corner pillars. */
PART("lantern", BOX, SNOW_OBJECT, 0.4175, 0.4175, 0.36, 0.5825, 0.5825, 0.40, 0, SURFACE_ONLY)
PART("lantern", BOX, SNOW_OBJECT, 0.4175, 0.4175, 0.47, 0.5825, 0.5825, 0.50, 0, SURFACE_ONLY)
PART("lantern", BOX, SNOW_OBJECT, 0.4175, 0.4175, 0.40, 0.46, 0.46, 0.47, 0, SURFACE_ONLY)
PART("lantern", BOX, SNOW_OBJECT, 0.54, 0.4175, 0.40, 0.5825, 0.46, 0.47, 0, SURFACE_ONLY)
PART("lantern", BOX, SNOW_OBJECT, 0.4175, 0.54, 0.40, 0.46, 0.5825, 0.47, 0, SURFACE_ONLY)
PART("lantern", BOX, SNOW_OBJECT, 0.54, 0.54, 0.40, 0.5825, 0.5825, 0.47, 0, SURFACE_ONLY)
PART("lantern", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.50, 0.200, 0.200, 0.02, 0, 0) /* kasa: roof slab */
PART("lantern", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.52, 0.200, 0.045, 0.08, 0, 0) /* kasa: sloped roof */
PART("lantern", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.60, 0.030, 0.030, 0.03, 0, 0) /* neck */
PART("lantern", SPHERE, SNOW_OBJECT, 0.5, 0.5, 0.67, 0.045, 0, 0, 0, 0)         /* hoju: finial */
PART("lantern", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.70, 0.030, 0.000, 0.05, 0, 0) /* its tip */

/* An upright cylinder for the warm-object melt case (thesis Fig. 13). */
PART("cylinder", FRUSTUM, SNOW_OBJECT, 0.5, 0.5, 0.00, 0.10, 0.10, 0.45, 0, 0)
