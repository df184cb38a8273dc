/* bvh_packet.h -- the BVH of raycast.cl traversed by the W rays of one
 * frame.cl work-item together (a packet: a node is visited when any ray's
 * interval reaches its box), and the surface of the mesh hits.
 *
 * Same bytes as the scalar path (raycast.cl trace_bvh + mesh_surface):
 * - each ray-triangle test is intersect_triangle_sheared for W lanes: the
 *   same operations in the same order and with the same contractions, so
 *   every lane's (t, u, v) is bit for bit the scalar one;
 * - the winner is the smallest t, ties to the lower triangle index (the rule
 *   trace_bvh keeps too), which does not depend on the order nodes are
 *   visited in; both traversals skip only boxes that no ray reaches before
 *   its best hit (box_entry's conservative test), so both find that winner;
 * - the surface of a hit (float64 refinement where the device has it,
 *   normals, material, face_camera) is raycast.cl's own mesh_surface, per
 *   lane: a hit pixel costs what it costs in the ray caster.
 *
 * Included by frame.cl after raycast.cl with HAS_MESH=1 (W = PBRVIZ_WIDTH,
 * REAL/RINT the W-lane types of common.h). Static functions only: the NumPy
 * twins are those of raycast.cl's non-static ones.
 */
#ifndef PBRVIZ_BVH_PACKET_H
#define PBRVIZ_BVH_PACKET_H
#if HAS_MESH

/* W lanes of scalars, addressable one lane at a time */
typedef union { REAL v; float a[PBRVIZ_WIDTH]; } pk_real;
typedef union { RINT v; int a[PBRVIZ_WIDTH]; } pk_int;

/* a.x b.y - a.y b.x without fma, as edge_function */
static PBRVIZ_FN REAL pk_edge(REAL ax, REAL ay, REAL bx, REAL by)
{
#pragma OPENCL FP_CONTRACT OFF
    REAL p = ax * by;
    REAL q = ay * bx;
    return p - q;
}

/* The per-lane ray of the packet, as ray_shear sets it up: the permutation
 * (kz, flip) as three lane masks, the sheared constants S, the permuted
 * origin; 1 / rd for the boxes. `uni` >= 0: every lane has the same
 * permutation, uni = kz + 3 flip (the vertices are permuted once, as scalars). */
typedef struct {
    REAL3 ro, inv, S, pro;
    RINT k0, k1, fl;
    int uni;
} pk_ray;

/* ray_permute for W lanes of a vertex (scalar) */
static PBRVIZ_FN REAL3 pk_permute(const pk_ray* r, float3 a)
{
    if (r->uni >= 0) {
        int kz = r->uni % 3, flip = r->uni / 3;
        float3 p = kz == 0 ? a.yzx : (kz == 1 ? a.zxy : a);
        p = flip ? p.yxz : p;
        return r3_from(p);
    }
    REAL px = select(select((REAL)(a.x), (REAL)(a.z), r->k1), (REAL)(a.y), r->k0);
    REAL py = select(select((REAL)(a.y), (REAL)(a.x), r->k1), (REAL)(a.z), r->k0);
    REAL pz = select(select((REAL)(a.z), (REAL)(a.y), r->k1), (REAL)(a.x), r->k0);
    return r3(select(px, py, r->fl), select(py, px, r->fl), pz);
}

/* ray_permute for W lanes of per-lane vectors */
static PBRVIZ_FN REAL3 pk_permute_v(RINT k0, RINT k1, RINT fl, REAL3 a)
{
    REAL px = select(select(a.x, a.z, k1), a.y, k0);
    REAL py = select(select(a.y, a.x, k1), a.z, k0);
    REAL pz = select(select(a.z, a.y, k1), a.x, k0);
    return r3(select(px, py, fl), select(py, px, fl), pz);
}

static PBRVIZ_FN pk_ray pk_setup(REAL3 ro, REAL3 rd)
{
    pk_ray r;
    r.ro = ro;
    r.inv = r3(1.0f / rd.x, 1.0f / rd.y, 1.0f / rd.z);
    REAL3 ad = r3(fabs(rd.x), fabs(rd.y), fabs(rd.z));
    r.k0 = (ad.x >= ad.y) & (ad.x >= ad.z);
    r.k1 = (!r.k0) & (ad.y >= ad.z);
    REAL3 d = pk_permute_v(r.k0, r.k1, (RINT)(0), rd);
    r.fl = d.z < 0.0f;
    d = pk_permute_v(r.k0, r.k1, r.fl, rd);
    r.S = r3(d.x / d.z, d.y / d.z, 1.0f / d.z);
    r.pro = pk_permute_v(r.k0, r.k1, r.fl, ro);
    RINT code = select(select((RINT)(2), (RINT)(1), r.k1), (RINT)(0), r.k0) + select((RINT)(0), (RINT)(3), r.fl);
    r.uni = all(code == (RINT)(code.s0)) ? code.s0 : -1;
    return r;
}

/* intersect_triangle_sheared for W lanes: t (INFINITY on a miss), u, v */
static PBRVIZ_FN REAL pk_triangle(const pk_ray* r, float3 v0, float3 v1, float3 v2, REAL* uo, REAL* vo)
{
    REAL3 p0 = pk_permute(r, v0), p1 = pk_permute(r, v1), p2 = pk_permute(r, v2);
    REAL3 A = r3_sub(p0, r->pro), B = r3_sub(p1, r->pro), C = r3_sub(p2, r->pro);
    REAL3 S = r->S;
    REAL ax = A.x - S.x * A.z, ay = A.y - S.y * A.z;
    REAL bx = B.x - S.x * B.z, by = B.y - S.y * B.z;
    REAL cx = C.x - S.x * C.z, cy = C.y - S.y * C.z;
    REAL U = pk_edge(cx, cy, bx, by);
    REAL V = pk_edge(ax, ay, cx, cy);
    REAL W = pk_edge(bx, by, ax, ay);
    RINT miss = ((U < 0.0f) | (V < 0.0f) | (W < 0.0f)) & ((U > 0.0f) | (V > 0.0f) | (W > 0.0f));
    REAL det = U + V + W;
    miss |= det == 0.0f;
    REAL T = U * (S.z * A.z) + V * (S.z * B.z) + W * (S.z * C.z);
    REAL inv = 1.0f / det;
    REAL t = T * inv;
    miss |= !((t > 0.0f) & (t < INFINITY));
    *uo = V * inv;
    *vo = W * inv;
    return select(t, (REAL)(INFINITY), miss);
}

/* box_entry for W lanes: whether any lane's [0, t_max] reaches the box; *near
 * (when not null): the smallest entry of the lanes that reach it, to visit the
 * nearer child first (order only: the winner does not depend on it) */
static PBRVIZ_FN int pk_box(const pk_ray* r, float4 a, float4 b, REAL t_max, float* near)
{
    REAL3 t0 = r3_mul(r3_sub(r3_from(a.xyz), r->ro), r->inv);
    REAL3 t1 = r3_mul(r3_sub(r3_from(b.xyz), r->ro), r->inv);
    REAL lx = fmin(t0.x, t1.x), ly = fmin(t0.y, t1.y), lz = fmin(t0.z, t1.z);
    REAL hx = fmax(t0.x, t1.x), hy = fmax(t0.y, t1.y), hz = fmax(t0.z, t1.z);
    /* 0 * inf = NaN: the origin on a slab plane of an axis the ray is parallel to */
    RINT ox = (t0.x != t0.x) | (t1.x != t1.x), oy = (t0.y != t0.y) | (t1.y != t1.y);
    RINT oz = (t0.z != t0.z) | (t1.z != t1.z);
    lx = select(lx, (REAL)(-INFINITY), ox); hx = select(hx, (REAL)(INFINITY), ox);
    ly = select(ly, (REAL)(-INFINITY), oy); hy = select(hy, (REAL)(INFINITY), oy);
    lz = select(lz, (REAL)(-INFINITY), oz); hz = select(hz, (REAL)(INFINITY), oz);
    REAL tn = fmax(fmax(lx, ly), fmax(lz, (REAL)(0.0f)));
    REAL tf = fmin(fmin(hx, hy), fmin(hz, t_max)) * PBRVIZ_BVH_TFAR_SCALE;
    RINT reach = tn <= tf;
    if (near) *near = lanes_min_where(tn, reach);
    return any(reach);
}

/* Nearest triangle of every lane closer than its *t_best (ties: lower index);
 * updates *t_best, and *kind = 3, *index = the triangle (BVH order) where a
 * triangle wins. Nodes as trace_bvh. */
static PBRVIZ_FN void trace_bvh_packet(REAL3 ro, REAL3 rd, global const float4* nodes,
                                       global const float4* tris, REAL* t_best, RINT* kind, RINT* index)
{
    pk_ray r = pk_setup(ro, rd);
    REAL tb = *t_best;
    RINT hk = (RINT)(-1);
    int stack[BVH_STACK_SIZE];
    int sp = 0;
    if (pk_box(&r, nodes[0], nodes[1], tb, 0)) {
        int node = 0;
        for (;;) {
            float4 a = nodes[2 * node], b = nodes[2 * node + 1];
            int first = as_int(a.w), count = as_int(b.w);
            if (count > 0) {
                for (int k = first; k < first + count; ++k) {
                    REAL u, v;
                    REAL t = pk_triangle(&r, tris[3 * k].xyz, tris[3 * k + 1].xyz, tris[3 * k + 2].xyz, &u, &v);
                    RINT win = (t < tb) | ((t == tb) & ((RINT)(k) < hk));
                    tb = select(tb, t, win);
                    hk = select(hk, (RINT)(k), win);
                }
            } else {
                int c0 = first, c1 = first + 1;
                float4 a0 = nodes[2 * c0], b0 = nodes[2 * c0 + 1], a1 = nodes[2 * c1], b1 = nodes[2 * c1 + 1];
                float n0, n1;
                int h0 = pk_box(&r, a0, b0, tb, &n0), h1 = pk_box(&r, a1, b1, tb, &n1);
                if (h0 && h1) {
                    if (n1 < n0) { int ci = c0; c0 = c1; c1 = ci; }
                    stack[sp++] = c1;
                    node = c0;
                    continue;
                }
                if (h0 || h1) { node = h0 ? c0 : c1; continue; }
            }
            /* pop the next node some lane can still reach before its best hit */
            int found = 0;
            while (sp > 0) {
                node = stack[--sp];
                if (pk_box(&r, nodes[2 * node], nodes[2 * node + 1], tb, 0)) { found = 1; break; }
            }
            if (!found) break;
        }
    }
    RINT won = hk >= 0;
    *t_best = tb;
    *kind = select(*kind, (RINT)(3), won);
    *index = select(*index, hk, won);
}

/* The mesh lanes (is_mesh) of the packet: raycast.cl's mesh_surface and
 * face_camera on each lane's own scalar ray (bit for bit what the ray caster
 * computes for that pixel), into *pos, *n and *mat. */
static PBRVIZ_FN void mesh_lanes(RINT is_mesh, RINT index, REAL3 ro, REAL3 rd, REAL x, float y, int parallel,
                                 global const CAM_D_TYPE* cam_d, global const float4* tris,
                                 global const float* tri_normals, global const int* tri_mat,
                                 REAL3* pos, REAL3* n, IDX* mat)
{
    pk_int m, ix, mt;
    pk_real ox, oy, oz, dx, dy, dz, xs, px, py, pz, nx, ny, nz;
    m.v = is_mesh; ix.v = index; mt.v = *mat;
    ox.v = ro.x; oy.v = ro.y; oz.v = ro.z; dx.v = rd.x; dy.v = rd.y; dz.v = rd.z; xs.v = x;
    px.v = pos->x; py.v = pos->y; pz.v = pos->z; nx.v = n->x; ny.v = n->y; nz.v = n->z;
    for (int i = 0; i < PBRVIZ_WIDTH; ++i) {
        if (!m.a[i]) continue;
        int k = ix.a[i];
        float3 o = (float3)(ox.a[i], oy.a[i], oz.a[i]), d = (float3)(dx.a[i], dy.a[i], dz.a[i]);
        float3 h = intersect_triangle(o, d, tris[3 * k].xyz, tris[3 * k + 1].xyz, tris[3 * k + 2].xyz);
        float3 p = o + h.x * d;
        float3 sn, gn;
        int mi;
        mesh_surface(k, h.y, h.z, xs.a[i], y, parallel, cam_d, tris, tri_normals, tri_mat, &p, &sn, &gn, &mi);
        sn = face_camera(sn, gn, d);
        px.a[i] = p.x; py.a[i] = p.y; pz.a[i] = p.z;
        nx.a[i] = sn.x; ny.a[i] = sn.y; nz.a[i] = sn.z;
        mt.a[i] = mi;
    }
    *pos = r3(px.v, py.v, pz.v);
    *n = r3(nx.v, ny.v, nz.v);
    *mat = mt.v;
}

#endif
#endif
