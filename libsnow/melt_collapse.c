/* Collapse (SPEC section 5, thesis step 2-6): 6-connected snow clumps with
 * nothing solid directly under any voxel fall by their largest free drop,
 * repeatedly, until none moves; temperatures (and deposit steps and latent
 * heat) travel with their voxels. A clump falling through the bottom is lost.
 *
 * A clump is supported exactly when one of its voxels sits on OBJECT or
 * GROUND (snow under a voxel is 6-adjacent, hence the same clump). So after
 * a step only clumps that touched a changed voxel can have lost support;
 * the labelling starts from those voxels, and a flood fill stops as soon as
 * it finds support (unless full_work asks for whole clumps). */
#include <stdlib.h>
#include <string.h>

#include "melt_internal.h"

typedef struct group {
    int64_t first, count; /* members[first .. first+count) */
    int64_t min_z, min_idx;
} group;

static snow_status reserve(int64_t **a, int64_t *cap, int64_t need, const char *what)
{
    if (need <= *cap) return SNOW_OK;
    int64_t c = *cap ? *cap : 4096;
    while (c < need) c *= 2;
    int64_t *p = realloc(*a, (size_t)c * sizeof *p);
    SNOW_RETURN_IF(p == NULL, SNOW_ERR_NOMEM, "melt collapse: out of memory for %lld %s", (long long)c, what);
    *a = p;
    *cap = c;
    return SNOW_OK;
}

static uint32_t next_stamp(snow_melt *m)
{
    if (m->stamp_value == UINT32_MAX - 1) {
        memset(m->stamp, 0, (size_t)m->count * sizeof *m->stamp);
        m->stamp_value = 0;
    }
    return ++m->stamp_value;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static int cmp_group(const void *a, const void *b)
{
    const group *g = a, *h = b;
    if (g->min_z != h->min_z) return (g->min_z > h->min_z) - (g->min_z < h->min_z);
    return (g->min_idx > h->min_idx) - (g->min_idx < h->min_idx);
}

/* In-grid 6-neighbours of idx (connectivity ignores the mirror). */
static int neighbours6(const snow_melt *m, int64_t idx, int64_t out[6])
{
    int x = (int)(idx % m->nx), y = (int)(idx / m->nx % m->ny), z = (int)(idx / m->plane);
    int n = 0;
    if (x > 0) out[n++] = idx - 1;
    if (x < m->nx - 1) out[n++] = idx + 1;
    if (y > 0) out[n++] = idx - m->nx;
    if (y < m->ny - 1) out[n++] = idx + m->nx;
    if (z > 0) out[n++] = idx - m->plane;
    if (z < m->nz - 1) out[n++] = idx + m->plane;
    return n;
}

static int on_solid(const snow_melt *m, int64_t idx)
{
    if (idx < m->plane) return 0;
    uint8_t below = m->grid->material[idx - m->plane];
    return below == SNOW_OBJECT || below == SNOW_GROUND;
}

/* Flood fill from `seed`; a floating clump's voxels are appended to
 * m->members. Returns 1 if floating. */
static snow_status fill(snow_melt *m, int64_t seed, uint32_t pass_base, int whole, int *floating)
{
    const uint8_t *mat = m->grid->material;
    uint32_t gv = next_stamp(m);
    int64_t first = 0, last = 0; /* queue window; the queue keeps every visited voxel */
    int supported = 0;
    if (!whole) {
        /* The snow straight below the seed is its clump: if that column
         * stands on an object or the ground, the clump is supported, and
         * the fill need not look further (in a layer on the ground it would
         * visit every voxel within the layer's depth before it knew). */
        int64_t v = seed;
        while (v >= m->plane && mat[v - m->plane] == SNOW_SNOW) v -= m->plane;
        if (on_solid(m, v)) {
            m->profile.labelled += (seed - v) / m->plane + 1;
            *floating = 0;
            return SNOW_OK;
        }
    }
    SNOW_FORWARD(reserve(&m->queue, &m->queue_cap, 1, "queued voxels"));
    m->queue[last++] = seed;
    m->stamp[seed] = gv;
    while (first < last && (whole || !supported)) {
        int64_t v = m->queue[first++];
        if (on_solid(m, v)) supported = 1;
        int64_t nb[6];
        int n = neighbours6(m, v, nb);
        for (int k = 0; k < n; ++k) {
            int64_t w = nb[k];
            if (mat[w] != SNOW_SNOW) continue;
            if (m->stamp[w] >= pass_base && m->stamp[w] != gv) supported = 1; /* met a supported clump */
            if (m->stamp[w] >= pass_base) continue;
            SNOW_FORWARD(reserve(&m->queue, &m->queue_cap, last + 1, "queued voxels"));
            m->stamp[w] = gv;
            m->queue[last++] = w;
        }
    }
    m->profile.labelled += last;
    *floating = !supported;
    if (supported) return SNOW_OK;
    SNOW_FORWARD(reserve(&m->members, &m->members_cap, m->members_count + last, "clump voxels"));
    memcpy(m->members + m->members_count, m->queue, (size_t)last * sizeof *m->queue);
    m->members_count += last;
    return SNOW_OK;
}

/* Largest free drop of a clump whose voxels carry stamp gv: 0 if it touches
 * a voxel moved this pass (deferred), -1 if it falls out of the grid. */
static int64_t free_drop(const snow_melt *m, const int64_t *v, int64_t count, uint32_t gv, uint32_t moved)
{
    const uint8_t *mat = m->grid->material;
    int64_t best = -1;
    for (int64_t i = 0; i < count; ++i) {
        int64_t nb[6];
        int n = neighbours6(m, v[i], nb);
        for (int k = 0; k < n; ++k)
            if (m->stamp[nb[k]] == moved && mat[nb[k]] == SNOW_SNOW) return 0;
        int64_t gap = 0;
        int64_t w = v[i] - m->plane;
        for (; w >= 0; w -= m->plane, ++gap) {
            if (m->stamp[w] == gv) { gap = -1; break; }  /* another voxel of the clump sits below */
            if (mat[w] != SNOW_AIR) break;
        }
        if (gap < 0) continue;
        if (w < 0) continue;  /* nothing below this voxel down to the bottom */
        if (best < 0 || gap < best) best = gap;
    }
    return best;
}

static void extend_box(snow_melt *m, int64_t idx)
{
    int p[3] = {(int)(idx % m->nx), (int)(idx / m->nx % m->ny), (int)(idx / m->plane)};
    if (!m->filled_any) {
        for (int a = 0; a < 3; ++a) m->filled_box[a] = m->filled_box[a + 3] = p[a];
        m->filled_any = 1;
        return;
    }
    for (int a = 0; a < 3; ++a) {
        if (p[a] < m->filled_box[a]) m->filled_box[a] = p[a];
        if (p[a] > m->filled_box[a + 3]) m->filled_box[a + 3] = p[a];
    }
}

/* Moves (drop > 0) or removes (drop < 0) a clump, lowest voxels first. */
static void move_clump(snow_melt *m, int64_t *v, int64_t count, int64_t drop, uint32_t moved)
{
    uint8_t *mat = m->grid->material;
    float *T = m->grid->temperature;
    uint32_t *dep = m->grid->deposit_step;
    float *frac = m->melt_fraction;
    qsort(v, (size_t)count, sizeof *v, cmp_i64);
    for (int64_t i = 0; i < count; ++i) {
        int64_t from = v[i];
        if (drop > 0) {
            int64_t to = from - drop * m->plane;
            mat[to] = SNOW_SNOW;
            T[to] = T[from];
            m->temp[to] = m->temp[from]; /* the float64 state moves along (melt_heat.c) */
            if (dep) dep[to] = dep[from];
            if (frac) frac[to] = frac[from];
            m->stamp[to] = moved;
            melt_mark_changed(m, to);
            extend_box(m, to);
            v[i] = to;
        }
        /* Emptied; a higher voxel of the clump may move in later in this loop. */
        mat[from] = SNOW_AIR;
        T[from] = (float)m->def.t_air;
        if (dep) dep[from] = 0;
        if (frac) frac[from] = 0.0f;
        melt_mark_changed(m, from);
    }
}

snow_status melt_collapse(snow_melt *m, int full)
{
    const uint8_t *mat = m->grid->material;
    int whole = m->def.full_work;
    m->filled_any = 0;
    /* Seeds: every snow voxel, or the snow around this step's changes. */
    int64_t *seeds = NULL, seed_count = 0, seed_cap = 0;
    snow_status rc = SNOW_OK;
    if (full) {
        for (int64_t r = 0; rc == SNOW_OK && r < m->run_count; ++r) {
            const melt_run *run = &m->runs[r];
            int64_t base = ((int64_t)run->z * m->ny + run->y) * m->nx;
            rc = reserve(&seeds, &seed_cap, seed_count + (run->x1 - run->x0), "seeds");
            for (int x = run->x0; rc == SNOW_OK && x < run->x1; ++x) seeds[seed_count++] = base + x;
        }
    } else {
        int64_t changed = m->changed_count;
        for (int64_t i = 0; rc == SNOW_OK && i < changed; ++i) {
            int64_t nb[6];
            int n = neighbours6(m, m->changed_list[i], nb);
            rc = reserve(&seeds, &seed_cap, seed_count + n, "seeds");
            for (int k = 0; rc == SNOW_OK && k < n; ++k)
                if (mat[nb[k]] == SNOW_SNOW) seeds[seed_count++] = nb[k];
        }
    }
    group *groups = NULL;
    int64_t group_cap = 0;
    while (rc == SNOW_OK && seed_count > 0) {
        /* Label from the seeds; collect the floating clumps. */
        uint32_t pass_base = m->stamp_value + 1;
        int64_t group_count = 0;
        m->members_count = 0;
        for (int64_t s = 0; rc == SNOW_OK && s < seed_count; ++s) {
            int64_t seed = seeds[s];
            if (mat[seed] != SNOW_SNOW || m->stamp[seed] >= pass_base) continue;
            int64_t first = m->members_count;
            int floating;
            rc = fill(m, seed, pass_base, whole, &floating);
            if (rc != SNOW_OK || !floating) continue;
            if (group_count == group_cap) {
                int64_t cap = group_cap ? 2 * group_cap : 64;
                group *g = realloc(groups, (size_t)cap * sizeof *g);
                if (g == NULL) { rc = snow_fail(SNOW_ERR_NOMEM, "melt collapse: out of memory for clumps"); break; }
                groups = g;
                group_cap = cap;
            }
            group *g = &groups[group_count++];
            g->first = first;
            g->count = m->members_count - first;
            g->min_idx = INT64_MAX;
            for (int64_t i = first; i < m->members_count; ++i)
                if (m->members[i] < g->min_idx) g->min_idx = m->members[i];
            g->min_z = g->min_idx / m->plane;
        }
        if (rc != SNOW_OK || group_count == 0) break;
        /* Drop them lowest first; a clump touching one that moved waits for the next pass. */
        qsort(groups, (size_t)group_count, sizeof *groups, cmp_group);
        uint32_t moved = next_stamp(m);
        seed_count = 0;
        int64_t drops_before = m->profile.drops;
        for (int64_t gi = 0; rc == SNOW_OK && gi < group_count; ++gi) {
            group *g = &groups[gi];
            int64_t *v = m->members + g->first;
            uint32_t gv = m->stamp[v[0]];
            int64_t drop = free_drop(m, v, g->count, gv, moved);
            if (drop == 0) {
                rc = reserve(&seeds, &seed_cap, seed_count + g->count, "seeds");
                if (rc == SNOW_OK) memcpy(seeds + seed_count, v, (size_t)g->count * sizeof *v);
                seed_count += g->count;
                continue;
            }
            move_clump(m, v, g->count, drop, moved);
            m->profile.drops += 1;
            if (drop < 0) {
                m->profile.lost += g->count;
                continue;
            }
            rc = reserve(&seeds, &seed_cap, seed_count + g->count, "seeds");
            if (rc == SNOW_OK) memcpy(seeds + seed_count, v, (size_t)g->count * sizeof *v);
            seed_count += g->count;
        }
        m->snow_dirty = 2;
        /* Every pass moves a clump down or out, so the sum of the snow's
         * heights falls and the loop ends within the grid; a pass that moved
         * none would repeat forever (only a grid broken mid-step does that). */
        if (rc == SNOW_OK && m->profile.drops == drops_before)
            rc = snow_fail(SNOW_ERR_INTERNAL, "melt collapse: %lld floating clumps cannot move (a material code "
                           "outside 0..3 written during the step?)", (long long)group_count);
    }
    free(seeds);
    free(groups);
    if (rc == SNOW_OK && m->failed != SNOW_OK) rc = snow_fail(m->failed, "melt: out of memory for changed voxels");
    return rc;
}
