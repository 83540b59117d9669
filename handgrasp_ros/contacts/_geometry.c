/* Compiled geometry kernels of the contacts layer: capsule-to-object distances, the
 * first-contact search of planar capsule fingers, and the nearest surface point of a mesh.
 *
 * search(): the compiled twin of the Python search loop (FirstContactSolver._search in
 * search.py) on a planar finger (PlanarSweep in sweep.py: the certificates are explained
 * there; the finger buffer is packed by kernel.py from the finger's planar chain,
 * hand/chain.py), with its own distances in place of coal's; every step still rests on a
 * lower bound of the distance:
 *
 * - convex parts: GJK (van den Bergen's form) on the part's vertices keeps a point v of the
 *   Minkowski difference C = P - S (part minus the capsule's axis segment) and the support
 *   point w of C along -v; every x in C has v . x >= v . w, so dist(S, P) >= v . w / |v| (the
 *   bound returned); it stops when |v|^2 - v . w <= 1e-12 |v|^2, i.e. within ~1e-12 relative
 *   of the exact distance (coal's own GJK stops up to ~5e-7 m above it);
 * - non-convex parts: the exact distance from the segment to the part's triangles (Ericson's
 *   closest-point routines), skipping leaves (runs of nearby triangles) and triangles whose
 *   bounding sphere is no nearer than the best so far; like a BVH, it measures to the surface.
 *
 * - analytic primitives (prims row kind > 0; their vertices are not used): a sphere's distance is
 *   the segment-point distance minus the radii, a capsule's the segment-segment distance minus
 *   the radii (both exact), a cylinder's GJK on its support function (centre - h sign(a . v) a
 *   - r v_perp / |v_perp|), so no tessellation stands between the search and the solid.
 *
 * The capsule's distance is the segment's minus its radius. The second-order (slab) step uses
 * the exact support of the object (its vertices, or a primitive's closed form) along the
 * witness direction. At the stop every near pair carries the capsule's surface normal, from the
 * axis point nearest the part's witness to it: the contact normal at an edge or a vertex.
 *
 * nearest_on_mesh(): the candidate search of surface.nearest_surface_point_planes (see there).
 *
 * Finger buffer (float64), n links:
 *   [0] n, [1..3] o0, [4..6] w,
 *   cum[n], rates[n], V[n], step[(n-1) * 9],
 *   per link (LINK_STRIDE): capsule flag, radius, E0[9], E1[9], A0, A1, P0, P1, Z[9], R
 *   (E_i, Z: axis ends and bounding-sphere centre as X1, X2, X3; A_i direction-free and P_i
 *   planar acceleration bounds; R: the link's bounding-sphere radius).
 * Object: ContactScene.kernel_object (contact_query.py), palm frame.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#define LINK_STRIDE 34
#define MAX_LINKS 8

typedef struct { double x, y, z; } v3;

static inline v3 V3(double x, double y, double z) { v3 r = {x, y, z}; return r; }
static inline v3 vsub(v3 a, v3 b) { return V3(a.x - b.x, a.y - b.y, a.z - b.z); }
static inline v3 vadd(v3 a, v3 b) { return V3(a.x + b.x, a.y + b.y, a.z + b.z); }
static inline v3 vscale(v3 a, double s) { return V3(a.x * s, a.y * s, a.z * s); }
static inline double vdot(v3 a, v3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline double clamp01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }
static inline v3 vcross(v3 a, v3 b) {
    return V3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

/* The nearest point of triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5)
 * and the feature it lies on: a vertex, an edge or the interior (a zero-area triangle: a). */
enum { R_A, R_B, R_C, R_AB, R_AC, R_BC, R_ABC };
static v3 triangle_nearest(v3 p, v3 a, v3 b, v3 c, int *region) {
    v3 ab = vsub(b, a), ac = vsub(c, a), ap = vsub(p, a);
    double d1 = vdot(ab, ap), d2 = vdot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) { *region = R_A; return a; }
    v3 bp = vsub(p, b);
    double d3 = vdot(ab, bp), d4 = vdot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) { *region = R_B; return b; }
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) { *region = R_AB; return vadd(a, vscale(ab, d1 / (d1 - d3))); }
    v3 cp = vsub(p, c);
    double d5 = vdot(ab, cp), d6 = vdot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) { *region = R_C; return c; }
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) { *region = R_AC; return vadd(a, vscale(ac, d2 / (d2 - d6))); }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        *region = R_BC;
        return vadd(b, vscale(vsub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))));
    }
    double den = va + vb + vc;
    if (den == 0.0) { *region = R_A; return a; }
    *region = R_ABC;
    return vadd(a, vadd(vscale(ab, vb / den), vscale(ac, vc / den)));
}

static inline v3 closest_on_triangle(v3 p, v3 a, v3 b, v3 c) {
    int region;
    return triangle_nearest(p, a, b, c, &region);
}

/* ------------------------------------------------------------------ GJK */
typedef struct {
    int n;
    v3 w[4], a[4], b[4]; /* Minkowski point, part point, segment point */
} simplex;

/* closest point to the origin on segment (0, 1) of s; keeps the supporting vertices */
static v3 closest_segment(simplex *s) {
    v3 A = s->w[0], B = s->w[1];
    v3 AB = vsub(B, A);
    double t = -vdot(A, AB), dd = vdot(AB, AB);
    if (t <= 0.0 || dd <= 0.0) { s->n = 1; return A; }
    if (t >= dd) { s->w[0] = s->w[1]; s->a[0] = s->a[1]; s->b[0] = s->b[1]; s->n = 1; return B; }
    t /= dd;
    s->n = 2;
    /* barycentric weights kept implicitly: recomputed by part_witness() */
    return vadd(A, vscale(AB, t));
}

/* closest point to the origin on triangle (0, 1, 2) of s; reduces s to the feature it lies on */
static v3 closest_triangle(simplex *s) {
    int region;
    v3 q = triangle_nearest(V3(0, 0, 0), s->w[0], s->w[1], s->w[2], &region);
    simplex t = *s;
    static const int keep[7][3] = {{0}, {1}, {2}, {0, 1}, {0, 2}, {1, 2}, {0, 1, 2}};
    static const int size[7] = {1, 1, 1, 2, 2, 2, 3};
    s->n = size[region];
    for (int k = 0; k < s->n; ++k) {
        s->w[k] = t.w[keep[region][k]];
        s->a[k] = t.a[keep[region][k]];
        s->b[k] = t.b[keep[region][k]];
    }
    return q;
}

/* 1 when the origin and d lie on opposite sides of plane (a, b, c), or the tetrahedron is flat */
static int origin_outside(v3 a, v3 b, v3 c, v3 d) {
    v3 nrm = vcross(vsub(b, a), vsub(c, a));
    double sp = -vdot(a, nrm), sd = vdot(vsub(d, a), nrm);
    double scale = vdot(nrm, nrm);
    if (sd * sd <= 1e-24 * scale * vdot(vsub(d, a), vsub(d, a))) return 1;
    return sp * sd < 0.0;
}

/* closest point on a tetrahedron; returns 0 with s->n = 4 when the origin is inside */
static v3 closest_tetrahedron(simplex *s, int *inside) {
    static const int faces[4][4] = {{0, 1, 2, 3}, {0, 2, 3, 1}, {0, 3, 1, 2}, {1, 3, 2, 0}};
    double best = INFINITY;
    v3 bestp = V3(0, 0, 0);
    simplex bests = *s;
    int any = 0;
    for (int f = 0; f < 4; ++f) {
        const int *ix = faces[f];
        if (!origin_outside(s->w[ix[0]], s->w[ix[1]], s->w[ix[2]], s->w[ix[3]])) continue;
        any = 1;
        simplex t;
        t.n = 3;
        for (int k = 0; k < 3; ++k) { t.w[k] = s->w[ix[k]]; t.a[k] = s->a[ix[k]]; t.b[k] = s->b[ix[k]]; }
        v3 p = closest_triangle(&t);
        double dd = vdot(p, p);
        if (dd < best) { best = dd; bestp = p; bests = t; }
    }
    if (!any) { *inside = 1; return V3(0, 0, 0); }
    *inside = 0;
    *s = bests;
    return bestp;
}

/* the part point of v, the simplex's nearest point to the origin (its barycentric weights) */
static v3 part_witness(const simplex *s, v3 v) {
    if (s->n == 1) return s->a[0];
    if (s->n == 2) {
        v3 d = vsub(s->w[1], s->w[0]);
        double dd = vdot(d, d);
        double t = dd > 0.0 ? clamp01(vdot(vsub(v, s->w[0]), d) / dd) : 0.0;
        return vadd(s->a[0], vscale(vsub(s->a[1], s->a[0]), t));
    }
    /* v = w0 + u (w1 - w0) + t (w2 - w0) */
    v3 e1 = vsub(s->w[1], s->w[0]), e2 = vsub(s->w[2], s->w[0]), r = vsub(v, s->w[0]);
    double a11 = vdot(e1, e1), a12 = vdot(e1, e2), a22 = vdot(e2, e2);
    double b1 = vdot(r, e1), b2 = vdot(r, e2);
    double det = a11 * a22 - a12 * a12;
    double u = 0.0, t = 0.0;
    if (det > 0.0) { u = (b1 * a22 - b2 * a12) / det; t = (a11 * b2 - a12 * b1) / det; }
    return vadd(s->a[0], vadd(vscale(vsub(s->a[1], s->a[0]), u), vscale(vsub(s->a[2], s->a[0]), t)));
}

/* A convex part for GJK: its vertices (prim NULL) or an analytic solid (prim: see the object). */
typedef struct {
    const double *P;    /* np x 3 vertices */
    int np;
    const double *prim; /* kind, centre (3), unit axis (3), radius, half length; NULL: vertices */
} convex_part;

enum { PRIM_MESH = 0, PRIM_SPHERE = 1, PRIM_CAPSULE = 2, PRIM_CYLINDER = 3 };

/* the point of the part minimising v . a (its support along -v) */
static inline v3 part_support(const convex_part *c, v3 v) {
    if (c->prim) { /* a cylinder (spheres and capsules have closed forms, see part_distance) */
        const double *q = c->prim;
        v3 ctr = V3(q[1], q[2], q[3]), ax = V3(q[4], q[5], q[6]);
        double va = vdot(v, ax);
        v3 perp = vsub(v, vscale(ax, va));
        perp = vsub(perp, vscale(ax, vdot(perp, ax))); /* again: a round-off residual of a v along
                                                        * the axis must stay off the axis */
        double pn = sqrt(vdot(perp, perp));
        v3 a = vsub(ctr, vscale(ax, va > 0.0 ? q[8] : (va < 0.0 ? -q[8] : 0.0)));
        if (pn > 1e-300) a = vsub(a, vscale(perp, q[7] / pn));
        return a;
    }
    const double *P = c->P;
    double best = INFINITY;
    int bi = 0;
    for (int i = 0; i < c->np; ++i) {
        double t = P[3 * i] * v.x + P[3 * i + 1] * v.y + P[3 * i + 2] * v.z;
        if (t < best) { best = t; bi = i; }
    }
    return V3(P[3 * bi], P[3 * bi + 1], P[3 * bi + 2]);
}

/* Lower bound of the distance between segment (e0, e1) and a convex part (>= 0; 0 when they
 * intersect), the unit direction segment -> part in *dir (zero when unknown). On vertices GJK
 * ends on the exact nearest feature; on a cylinder (smooth) it converges to the 1e-12 criterion
 * below or its iteration cap, the bound staying a bound either way. */
static inline double gjk_segment(const convex_part *cp, v3 e0, v3 e1, v3 *dir, v3 *wa) {
    simplex s;
    v3 mid = vscale(vadd(e0, e1), 0.5);
    s.n = 1;
    {
        /* support of C along -(c0 - mid), c0 a point of the part: a good first point */
        v3 c0 = cp->prim ? V3(cp->prim[1], cp->prim[2], cp->prim[3]) : V3(cp->P[0], cp->P[1], cp->P[2]);
        v3 d = vsub(c0, mid);
        if (cp->prim && vdot(d, d) == 0.0) d = V3(1.0, 0.0, 0.0);
        s.a[0] = part_support(cp, d);
        s.b[0] = vdot(e0, d) >= vdot(e1, d) ? e0 : e1;
    }
    s.w[0] = vsub(s.a[0], s.b[0]);
    v3 v = s.w[0];
    double lb = 0.0;
    *dir = V3(0, 0, 0);
    int iters = cp->prim ? 256 : 64;
    for (int it = 0; it < iters; ++it) {
        double vv = vdot(v, v);
        if (vv <= 1e-30) { lb = 0.0; *dir = V3(0, 0, 0); break; }
        /* support of C = P - S along -v: part point minimising v . a, segment end maximising v . b */
        v3 a = part_support(cp, v);
        v3 b = vdot(e0, v) >= vdot(e1, v) ? e0 : e1;
        v3 w = vsub(a, b);
        double vw = vdot(v, w);
        double nv = sqrt(vv);
        if (vw > 0.0 && vw / nv > lb) { lb = vw / nv; *dir = vscale(v, 1.0 / nv); }
        if (vv - vw <= 1e-12 * vv) break;
        int dup = 0;
        for (int k = 0; k < s.n; ++k)
            if (s.w[k].x == w.x && s.w[k].y == w.y && s.w[k].z == w.z) dup = 1;
        if (dup) break;
        s.w[s.n] = w; s.a[s.n] = a; s.b[s.n] = b; s.n += 1;
        if (s.n == 2) v = closest_segment(&s);
        else if (s.n == 3) v = closest_triangle(&s);
        else {
            int inside = 0;
            v = closest_tetrahedron(&s, &inside);
            if (inside && cp->prim && lb > 0.0) {
                /* a smooth part's simplex can flatten until round-off puts the origin "inside";
                 * lb > 0 proves it is not: restart from the latest support point */
                s.w[0] = w; s.a[0] = a; s.b[0] = b; s.n = 1;
                v = w;
                continue;
            }
            if (inside) { lb = 0.0; *dir = V3(0, 0, 0); break; }
        }
    }
    if (lb > 0.0 && dir->x == 0.0 && dir->y == 0.0 && dir->z == 0.0) lb = 0.0;
    if (wa) *wa = part_witness(&s, v);
    return lb;
}

/* ------------------------------------------------------------------ triangle meshes */
/* nearest points of segments p1 q1 and p2 q2: Ericson 5.1.9 */
static void closest_segments(v3 p1, v3 q1, v3 p2, v3 q2, v3 *c1, v3 *c2) {
    v3 d1 = vsub(q1, p1), d2 = vsub(q2, p2), r = vsub(p1, p2);
    double a = vdot(d1, d1), e = vdot(d2, d2), f = vdot(d2, r);
    double s, t;
    const double eps = 1e-300;
    if (a <= eps && e <= eps) { s = t = 0.0; }
    else if (a <= eps) { s = 0.0; t = clamp01(f / e); }
    else {
        double c = vdot(d1, r);
        if (e <= eps) { t = 0.0; s = clamp01(-c / a); }
        else {
            double b = vdot(d1, d2), den = a * e - b * b;
            s = den > 0.0 ? clamp01((b * f - c * e) / den) : 0.0;
            t = (b * s + f) / e;
            if (t < 0.0) { t = 0.0; s = clamp01(-c / a); }
            else if (t > 1.0) { t = 1.0; s = clamp01((b - c) / a); }
        }
    }
    *c1 = vadd(p1, vscale(d1, s));
    *c2 = vadd(p2, vscale(d2, t));
}

/* distance from segment (e0, e1) to triangle T (9 floats); nearest points in *ps (segment), *pt */
static double segment_triangle(v3 e0, v3 e1, const double *T, v3 *ps, v3 *pt) {
    v3 a = V3(T[0], T[1], T[2]), b = V3(T[3], T[4], T[5]), c = V3(T[6], T[7], T[8]);
    v3 n = vcross(vsub(b, a), vsub(c, a));
    double s0 = vdot(n, vsub(e0, a)), s1 = vdot(n, vsub(e1, a));
    if ((s0 <= 0.0 && s1 >= 0.0) || (s0 >= 0.0 && s1 <= 0.0)) {
        if (s0 != s1) { /* the segment crosses the plane: inside the triangle? */
            v3 x = vadd(e0, vscale(vsub(e1, e0), s0 / (s0 - s1)));
            if (vdot(n, vcross(vsub(b, a), vsub(x, a))) >= 0.0 && vdot(n, vcross(vsub(c, b), vsub(x, b))) >= 0.0 &&
                vdot(n, vcross(vsub(a, c), vsub(x, c))) >= 0.0) {
                *ps = x; *pt = x;
                return 0.0;
            }
        }
    }
    /* apart (or coplanar): the nearest pair has an end of the segment or an edge of the triangle */
    double best = INFINITY;
    v3 q = closest_on_triangle(e0, a, b, c);
    double d = vdot(vsub(q, e0), vsub(q, e0));
    if (d < best) { best = d; *ps = e0; *pt = q; }
    q = closest_on_triangle(e1, a, b, c);
    d = vdot(vsub(q, e1), vsub(q, e1));
    if (d < best) { best = d; *ps = e1; *pt = q; }
    v3 E[4] = {a, b, c, a};
    for (int k = 0; k < 3; ++k) {
        v3 c1, c2;
        closest_segments(e0, e1, E[k], E[k + 1], &c1, &c2);
        d = vdot(vsub(c2, c1), vsub(c2, c1));
        if (d < best) { best = d; *ps = c1; *pt = c2; }
    }
    return sqrt(best);
}

static double point_segment(v3 p, v3 e0, v3 e1) {
    v3 h = vsub(e1, e0);
    double hh = vdot(h, h);
    double t = hh > 0.0 ? clamp01(vdot(vsub(p, e0), h) / hh) : 0.0;
    v3 x = vsub(vadd(e0, vscale(h, t)), p);
    return sqrt(vdot(x, x));
}

/* ------------------------------------------------------------------ the object */
typedef struct {
    const double *verts;       /* N x 3, every part's vertices */
    const int *offsets;        /* P + 1: part p's vertices */
    const double *spheres;     /* P x 4: part bounding spheres */
    const double *tris;        /* M x 9: triangles of the non-convex parts, leaf by leaf */
    const double *tri_spheres; /* M x 4: triangle bounding spheres */
    const double *leaf_spheres; /* L x 4: leaf bounding spheres */
    const int *leaf_start;     /* L + 1: leaf l's triangles */
    const int *part_leaves;    /* P + 1: part p's leaves (none: a convex part, GJK on its vertices) */
    const double *prims;       /* P x 9: kind (PRIM_*), centre, unit axis, radius, half length */
    int nparts, nverts, ntris, nleaves;
    double *lb;                /* scratch, L */
} object;

/* exact distance from segment (e0, e1) to the surface of mesh part p, and the unit direction
 * segment -> part: leaves (runs of nearby triangles, see ContactScene.kernel_object) and then
 * triangles whose bounding sphere is no nearer than the best distance so far are skipped; the
 * nearest leaf goes first */
static double mesh_distance(const object *o, int p, v3 e0, v3 e1, double upper, v3 *dir, v3 *wa) {
    int l0 = o->part_leaves[p], l1 = o->part_leaves[p + 1];
    double best = upper;
    int first = -1;
    for (int l = l0; l < l1; ++l) {
        const double *S = o->leaf_spheres + 4 * l;
        double b = point_segment(V3(S[0], S[1], S[2]), e0, e1) - S[3];
        o->lb[l] = b;
        if (first < 0 || b < o->lb[first]) first = l;
    }
    v3 ps = V3(0, 0, 0), pt = ps, bs = ps, bt = ps;
    int found = 0;
    for (int k = -1; k < l1 - l0 && best > 0.0; ++k) {
        int l = k < 0 ? first : l0 + k;
        if (l < 0 || (k >= 0 && l == first) || o->lb[l] >= best) continue;
        for (int t = o->leaf_start[l]; t < o->leaf_start[l + 1]; ++t) {
            const double *S = o->tri_spheres + 4 * t;
            if (point_segment(V3(S[0], S[1], S[2]), e0, e1) - S[3] >= best) continue;
            double d = segment_triangle(e0, e1, o->tris + 9 * t, &ps, &pt);
            if (d < best) {
                best = d; bs = ps; bt = pt; found = 1;
                if (best <= 0.0) break;
            }
        }
    }
    *dir = V3(0, 0, 0);
    if (found && best > 0.0) *dir = vscale(vsub(bt, bs), 1.0 / best);
    if (wa) *wa = bt;
    return best;
}

/* segment to part p (GJK or triangles; see above); *wa: the part's nearest point when wa.
 * Analytic parts: a sphere is its centre point and a capsule its axis segment grown by the
 * radius, so their distance is the segment's point or segment distance minus the radius
 * (exact, negative when overlapping); a cylinder runs GJK on its support function. */
static double part_distance(const object *o, int p, v3 e0, v3 e1, double upper, v3 *dir, v3 *wa) {
    const double *q = o->prims + 9 * p;
    int kind = (int)q[0];
    if (kind == PRIM_SPHERE || kind == PRIM_CAPSULE) {
        v3 c = V3(q[1], q[2], q[3]), ax = V3(q[4], q[5], q[6]);
        v3 ps, pt;
        closest_segments(e0, e1, vsub(c, vscale(ax, q[8])), vadd(c, vscale(ax, q[8])), &ps, &pt);
        v3 d = vsub(pt, ps);
        double dd = sqrt(vdot(d, d));
        *dir = dd > 0.0 ? vscale(d, 1.0 / dd) : V3(0, 0, 0);
        if (wa) *wa = vsub(pt, vscale(*dir, q[7]));
        return dd - q[7];
    }
    if (kind == PRIM_CYLINDER) {
        convex_part cp = {NULL, 0, q};
        return gjk_segment(&cp, e0, e1, dir, wa);
    }
    if (o->part_leaves[p + 1] > o->part_leaves[p]) return mesh_distance(o, p, e0, e1, upper, dir, wa);
    convex_part cp = {o->verts + 3 * o->offsets[p], o->offsets[p + 1] - o->offsets[p], NULL};
    return gjk_segment(&cp, e0, e1, dir, wa);
}

/* capsule (segment e0 e1, radius r) to object: lower bound of the distance (<= 0: overlap) and
 * the unit direction capsule -> object of the nearest part (zero when overlapping) */
static double capsule_distance(const object *o, v3 e0, v3 e1, double r, v3 *dir) {
    v3 mid = vscale(vadd(e0, e1), 0.5);
    v3 h = vscale(vsub(e1, e0), 0.5);
    double hl = sqrt(vdot(h, h));
    double best = INFINITY;
    *dir = V3(0, 0, 0);
    for (int p = 0; p < o->nparts; ++p) {
        const double *sp = o->spheres + 4 * p;
        v3 c = V3(sp[0], sp[1], sp[2]);
        double lbs = sqrt(vdot(vsub(mid, c), vsub(mid, c))) - hl - sp[3];
        if (lbs >= best) continue;
        v3 d;
        double g = part_distance(o, p, e0, e1, best, &d, NULL);
        if (g < best) { best = g; *dir = d; }
        if (best <= 0.0) break;
    }
    return best - r;
}

/* min n . x over the object (unit n): its vertices', or a primitive's closed form
 * (c . n - h |a . n| - r for a sphere or capsule, - r sqrt(1 - (a . n)^2) for a cylinder) */
static double support_min(const object *o, v3 n) {
    double m = INFINITY;
    for (int p = 0; p < o->nparts; ++p) {
        const double *q = o->prims + 9 * p;
        int kind = (int)q[0];
        double t;
        if (kind != PRIM_MESH) {
            double an = n.x * q[4] + n.y * q[5] + n.z * q[6];
            t = n.x * q[1] + n.y * q[2] + n.z * q[3] - q[8] * fabs(an);
            t -= kind == PRIM_CYLINDER ? q[7] * sqrt(fmax(0.0, 1.0 - an * an)) : q[7];
            if (t < m) m = t;
            continue;
        }
        const double *P = o->verts;
        for (int i = o->offsets[p]; i < o->offsets[p + 1]; ++i) {
            t = P[3 * i] * n.x + P[3 * i + 1] * n.y + P[3 * i + 2] * n.z;
            if (t < m) m = t;
        }
    }
    return m;
}

/* ------------------------------------------------------------------ the finger */
typedef struct {
    int n;
    v3 o0, w;
    const double *cum, *rates, *V, *step, *links;
} finger;

static inline v3 point9(v3 o, const double *X, double c, double sn, double u) {
    return V3(o.x + c * X[0] + sn * X[3] + u * X[6], o.y + c * X[1] + sn * X[4] + u * X[7],
              o.z + c * X[2] + sn * X[5] + u * X[8]);
}

/* joint origins o_0..o_j at fold s, and (c, sn, u) of link j's angle (PlanarChain.origins) */
static void origins(const finger *f, double s, int j, v3 *os, double *trig) {
    v3 o = f->o0;
    os[0] = o;
    for (int k = 0; k < j; ++k) {
        double sh = sin(0.5 * f->cum[k] * s), ch = cos(0.5 * f->cum[k] * s);
        double sn = 2.0 * sh * ch, u = 2.0 * sh * sh;
        o = point9(o, f->step + 9 * k, 1.0 - u, sn, u);
        os[k + 1] = o;
    }
    double sh = sin(0.5 * f->cum[j] * s), ch = cos(0.5 * f->cum[j] * s);
    trig[1] = 2.0 * sh * ch;
    trig[2] = 2.0 * sh * sh;
    trig[0] = 1.0 - trig[2];
}

/* sweep of link j over [0, s_max] misses every part's bounding sphere (see _sweep_misses_planar) */
static int sweep_misses(const finger *f, const object *o, int j, double s_max) {
    const double *L = f->links + LINK_STRIDE * j;
    v3 os[MAX_LINKS];
    double sm = 0.5 * s_max, trig[3];
    origins(f, sm, j, os, trig);
    v3 z = point9(os[j], L + 24, trig[0], trig[1], trig[2]);
    double grow = L[33] + f->V[j] * 0.5 * s_max;
    for (int p = 0; p < o->nparts; ++p) {
        const double *sp = o->spheres + 4 * p;
        v3 d = vsub(z, V3(sp[0], sp[1], sp[2]));
        if (sqrt(vdot(d, d)) - grow - sp[3] <= 0.0) return 0;
    }
    return 1;
}

/* the certified second-order step of PlanarSweep.slab_step (0 when it does not apply) */
static double slab_step(const finger *f, const object *o, int j, const v3 *os, const double *trig, v3 n,
                        double lev) {
    if (n.x == 0.0 && n.y == 0.0 && n.z == 0.0) return 0.0;
    const double *L = f->links + LINK_STRIDE * j;
    double radius = L[1];
    double cpl = support_min(o, n);
    v3 w = f->w;
    double nw = vdot(n, w);
    double perp = sqrt(fmax(0.0, 1.0 - nw * nw));
    double cj = f->cum[j];
    v3 rs = V3(0, 0, 0);
    for (int k = 0; k <= j; ++k) rs = vadd(rs, vscale(os[k], f->rates[k]));
    double step = INFINITY;
    for (int i = 0; i < 2; ++i) {
        double A = L[20 + i], Ap = L[22 + i] * perp;
        if (Ap < A) A = Ap;
        v3 e = point9(os[j], L + 2 + 9 * i, trig[0], trig[1], trig[2]);
        double m = cpl - radius - vdot(n, e) - lev;
        if (m <= 0.0) return 0.0;
        v3 d = vsub(vscale(e, cj), rs);
        double b = vdot(n, vcross(w, d));
        double t;
        if (A <= 0.0) t = b > 0.0 ? m / b : INFINITY;
        else t = (-b + sqrt(b * b + 2.0 * A * m)) / A;
        if (t < step) step = t;
    }
    return step;
}

/* link j's capsule axis ends at fold s (and the joint origins and angle, as origins()) */
static void link_axis(const finger *f, int j, double s, v3 *os, double *trig, v3 *e0, v3 *e1) {
    const double *L = f->links + LINK_STRIDE * j;
    origins(f, s, j, os, trig);
    *e0 = point9(os[j], L + 2, trig[0], trig[1], trig[2]);
    *e1 = point9(os[j], L + 11, trig[0], trig[1], trig[2]);
}

static double measure(const finger *f, const object *o, int j, double s, v3 *os, double *trig, v3 *dir) {
    v3 e0, e1;
    link_axis(f, j, s, os, trig, &e0, &e1);
    return capsule_distance(o, e0, e1, f->links[LINK_STRIDE * j + 1], dir);
}

/* the certified clear step of link j from its distance d (the longer of Lipschitz and slab) */
static double clear_step(const finger *f, const object *o, int j, double d, const v3 *os, const double *trig,
                         v3 dir, double lev, int slab, double slab_below) {
    double step = (d - lev) / f->V[j];
    if (slab && d < slab_below) {
        double s2 = slab_step(f, o, j, os, trig, dir, lev);
        if (s2 > step) step = s2;
    }
    return step;
}

enum { TOUCH = 0, NO_CONTACT = 1 };

static int buffer_of(PyObject *obj, Py_buffer *b, Py_ssize_t itemsize, const char *what) {
    if (PyObject_GetBuffer(obj, b, PyBUF_C_CONTIGUOUS) < 0) return -1;
    if (b->len % itemsize != 0) {
        PyBuffer_Release(b);
        PyErr_Format(PyExc_ValueError, "%s: buffer length %zd is not a multiple of %zd", what, b->len, itemsize);
        return -1;
    }
    return 0;
}

typedef struct {
    Py_buffer b[9];
    int n; /* buffers held */
} held;

static void release(held *h) {
    for (int i = 0; i < h->n; ++i) PyBuffer_Release(&h->b[i]);
    h->n = 0;
}

/* the object tuple (verts, offsets, spheres, tris, tri_spheres, leaf_spheres, leaf_start,
 * part_leaves, prims) -> o; 0 on success */
static int parse_object(PyObject *tup, object *o, held *h) {
    enum { NB = 9 };
    static const Py_ssize_t size[NB] = {24, 4, 32, 72, 32, 32, 4, 4, 72};
    static const char *name[NB] = {"verts", "offsets", "spheres", "tris", "tri_spheres", "leaf_spheres",
                                   "leaf_start", "part_leaves", "prims"};
    h->n = 0;
    if (!PyTuple_Check(tup) || PyTuple_GET_SIZE(tup) != NB) {
        PyErr_SetString(PyExc_TypeError, "object: a tuple of 9 arrays");
        return -1;
    }
    for (int i = 0; i < NB; ++i) {
        if (buffer_of(PyTuple_GET_ITEM(tup, i), &h->b[i], size[i], name[i]) < 0) { release(h); return -1; }
        h->n = i + 1;
    }
    o->verts = (const double *)h->b[0].buf;
    o->nverts = (int)(h->b[0].len / 24);
    o->offsets = (const int *)h->b[1].buf;
    o->spheres = (const double *)h->b[2].buf;
    o->nparts = (int)(h->b[2].len / 32);
    o->tris = (const double *)h->b[3].buf;
    o->ntris = (int)(h->b[3].len / 72);
    o->tri_spheres = (const double *)h->b[4].buf;
    o->leaf_spheres = (const double *)h->b[5].buf;
    o->nleaves = (int)(h->b[5].len / 32);
    o->leaf_start = (const int *)h->b[6].buf;
    o->part_leaves = (const int *)h->b[7].buf;
    o->prims = (const double *)h->b[8].buf;
    o->lb = NULL;
    const char *err = NULL;
    if (o->nparts < 1 || h->b[1].len / 4 != o->nparts + 1 || h->b[7].len / 4 != o->nparts + 1)
        err = "object: offsets do not match the part spheres";
    else if (h->b[8].len / 72 != o->nparts)
        err = "object: one primitive row per part";
    else if (h->b[4].len / 32 != o->ntris || h->b[6].len / 4 != o->nleaves + 1)
        err = "object: triangle or leaf arrays do not match";
    else if (o->offsets[0] != 0 || o->offsets[o->nparts] != o->nverts || o->part_leaves[0] != 0 ||
             o->part_leaves[o->nparts] != o->nleaves || o->leaf_start[0] != 0 || o->leaf_start[o->nleaves] != o->ntris)
        err = "object: offsets do not match the vertices, leaves or triangles";
    else {
        for (int p = 0; p < o->nparts && !err; ++p)
            if (o->offsets[p + 1] <= o->offsets[p] || o->part_leaves[p + 1] < o->part_leaves[p])
                err = "object: a part has no vertices";
        for (int l = 0; l < o->nleaves && !err; ++l)
            if (o->leaf_start[l + 1] <= o->leaf_start[l]) err = "object: a leaf has no triangles";
        for (int p = 0; p < o->nparts && !err; ++p) {
            const double *q = o->prims + 9 * p;
            if (!(q[0] == PRIM_MESH || q[0] == PRIM_SPHERE || q[0] == PRIM_CAPSULE || q[0] == PRIM_CYLINDER))
                err = "object: unknown primitive kind";
            else if (q[0] != PRIM_MESH && (!(q[7] > 0.0) || !(q[8] >= 0.0) ||
                                           fabs(q[4] * q[4] + q[5] * q[5] + q[6] * q[6] - 1.0) > 1e-9))
                err = "object: a primitive needs radius > 0, half length >= 0 and a unit axis";
            else if (q[0] != PRIM_MESH && o->part_leaves[p + 1] > o->part_leaves[p])
                err = "object: a primitive part has no triangles";
        }
    }
    if (!err && o->nleaves > 0) {
        o->lb = (double *)PyMem_Malloc(sizeof(double) * (size_t)o->nleaves);
        if (!o->lb) { release(h); PyErr_NoMemory(); return -1; }
    }
    if (err) {
        release(h);
        PyErr_SetString(PyExc_ValueError, err);
        return -1;
    }
    return 0;
}

PyDoc_STRVAR(search_doc,
"search(finger, object, s_max, tol, slab, slab_below, broad_phase, margin) -> (code, s, j, d, evals, near)\n\n"
"Conservative advancement of one planar finger (see the C source for the layouts; object:\n"
"(verts, offsets, spheres, tris, tri_spheres, leaf_spheres, leaf_start, part_leaves, prims)).\n"
"code 0: link j is within tol (m) of the object at fold s (d: its distance lower bound, m);\n"
"code 1: no contact up to s_max. evals: distance evaluations. near (code 0): at s, every\n"
"(link, part, distance, part point, capsule normal, axis ends e0 + e1 as 6 floats) within\n"
"margin (m) of touching, link by link; the capsule normal (unit, towards the part; zeros when\n"
"undefined) points from the capsule's axis to the part point.");

static PyObject *search(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *fo, *obj;
    double s_max, tol, slab_below, margin;
    int slab, broad;
    if (!PyArg_ParseTuple(args, "OOddidid", &fo, &obj, &s_max, &tol, &slab, &slab_below, &broad, &margin))
        return NULL;
    Py_buffer fb;
    if (buffer_of(fo, &fb, 8, "finger") < 0) return NULL;
    object o;
    memset(&o, 0, sizeof o);
    held h;
    if (parse_object(obj, &o, &h) < 0) { PyBuffer_Release(&fb); return NULL; }
    PyObject *ret = NULL;
    const double *F = (const double *)fb.buf;
    finger f;
    Py_ssize_t nf = fb.len / 8;
    f.n = nf > 0 ? (int)F[0] : 0;
    if (f.n < 1 || f.n > MAX_LINKS || nf != 7 + 3 * f.n + 9 * (f.n - 1) + LINK_STRIDE * f.n) {
        PyErr_SetString(PyExc_ValueError, "finger buffer has the wrong length for its link count");
        goto done;
    }
    f.o0 = V3(F[1], F[2], F[3]);
    f.w = V3(F[4], F[5], F[6]);
    f.cum = F + 7;
    f.rates = f.cum + f.n;
    f.V = f.rates + f.n;
    f.step = f.V + f.n;
    f.links = f.step + 9 * (f.n - 1);
    for (int j = 0; j < f.n; ++j)
        if (f.links[LINK_STRIDE * j] != 1.0) {
            PyErr_SetString(PyExc_ValueError, "every link must be one capsule");
            goto done;
        }
    {
        double lev = 0.5 * tol;
        double horizon[MAX_LINKS];
        v3 os[MAX_LINKS], dir;
        double trig[3];
        int evals = 0, code = NO_CONTACT, jt = -1;
        double st = s_max, dt = 0.0;
        for (int j = 0; j < f.n; ++j) {
            if (broad && sweep_misses(&f, &o, j, s_max)) { horizon[j] = INFINITY; continue; }
            double d = measure(&f, &o, j, 0.0, os, trig, &dir);
            ++evals;
            if (d <= tol) { code = TOUCH; jt = j; st = 0.0; dt = d; break; }
            horizon[j] = clear_step(&f, &o, j, d, os, trig, dir, lev, slab, slab_below);
        }
        while (jt < 0) {
            int j = 0;
            for (int k = 1; k < f.n; ++k)
                if (horizon[k] < horizon[j]) j = k;
            double s = horizon[j];
            if (!(s < s_max)) break;
            double d = measure(&f, &o, j, s, os, trig, &dir);
            ++evals;
            if (d <= tol) { code = TOUCH; jt = j; st = s; dt = d; break; }
            horizon[j] = s + clear_step(&f, &o, j, d, os, trig, dir, lev, slab, slab_below);
            if (evals > 1000000) {
                PyErr_SetString(PyExc_RuntimeError, "first-contact search did not converge");
                goto done;
            }
        }
        /* at the stop: every (link, part) pair within the margin, with the part's nearest point */
        PyObject *near = PyList_New(0);
        if (!near) goto done;
        for (int j = 0; jt >= 0 && j < f.n; ++j) {
            const double *L = f.links + LINK_STRIDE * j;
            v3 e0, e1;
            link_axis(&f, j, st, os, trig, &e0, &e1);
            v3 mid = vscale(vadd(e0, e1), 0.5), h = vscale(vsub(e1, e0), 0.5);
            double hl = sqrt(vdot(h, h));
            for (int p = 0; p < o.nparts; ++p) {
                const double *sp = o.spheres + 4 * p;
                v3 c = V3(sp[0], sp[1], sp[2]);
                if (sqrt(vdot(vsub(mid, c), vsub(mid, c))) - hl - sp[3] - L[1] > margin) continue;
                v3 wa = V3(0, 0, 0);
                double d = part_distance(&o, p, e0, e1, INFINITY, &dir, &wa) - L[1];
                if (d > margin) continue;
                /* the capsule's outward normal at the contact: from the axis point nearest wa to
                 * wa (well defined while wa is outside the axis: the radius is > 0) */
                v3 ax = vsub(e1, e0);
                double aa = vdot(ax, ax);
                v3 pa = vadd(e0, vscale(ax, aa > 0.0 ? clamp01(vdot(vsub(wa, e0), ax) / aa) : 0.0));
                v3 nl = vsub(wa, pa);
                double nn = sqrt(vdot(nl, nl));
                nl = nn > 1e-3 * L[1] ? vscale(nl, 1.0 / nn) : V3(0, 0, 0);
                PyObject *item = Py_BuildValue("(iid(ddd)(ddd)(dddddd))", j, p, d, wa.x, wa.y, wa.z, nl.x, nl.y,
                                               nl.z, e0.x, e0.y, e0.z, e1.x, e1.y, e1.z);
                if (!item || PyList_Append(near, item) < 0) { Py_XDECREF(item); Py_DECREF(near); goto done; }
                Py_DECREF(item);
            }
        }
        ret = Py_BuildValue("(ididiN)", code, st, jt, dt, evals, near);
    }
done:
    PyMem_Free(o.lb);
    PyBuffer_Release(&fb);
    release(&h);
    return ret;
}

PyDoc_STRVAR(distance_doc,
"capsule_distance(object, e0, e1, radius) -> (d, n)\n\n"
"Lower bound (m) of the distance from the capsule (axis e0-e1, radius) to the object (the\n"
"tuple of search()): GJK on convex parts, within ~1e-12 relative of the exact distance; exact\n"
"to the surface of mesh parts; <= 0: overlap. n: the unit direction capsule -> object (zeros\n"
"when overlapping). For tests.");

static PyObject *py_capsule_distance(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *obj;
    double a[3], b[3], r;
    if (!PyArg_ParseTuple(args, "O(ddd)(ddd)d", &obj, &a[0], &a[1], &a[2], &b[0], &b[1], &b[2], &r)) return NULL;
    object o;
    memset(&o, 0, sizeof o);
    held h;
    if (parse_object(obj, &o, &h) < 0) return NULL;
    v3 dir;
    double d = capsule_distance(&o, V3(a[0], a[1], a[2]), V3(b[0], b[1], b[2]), r, &dir);
    PyMem_Free(o.lb);
    release(&h);
    return Py_BuildValue("(d(ddd))", d, dir.x, dir.y, dir.z);
}

/* ------------------------------------------------------------------ nearest surface point */
PyDoc_STRVAR(nearest_doc,
"nearest_on_mesh(packed, p, tol) -> (k, x, d, on)\n\n"
"The nearest point x (distance d) to p on the triangles of packed (F x 17 float64: triangle\n"
"9, outward unit normal 3, plane offset 1, bounding sphere 4), on triangle k, and the faces\n"
"whose nearest point lies within tol of x, in face order (surface.nearest_surface_point_planes).\n"
"Only triangles whose plane or bounding sphere is within d + 2 tol of p are measured;\n"
"degenerate (zero-area) triangles are skipped. k = -1 when every triangle is degenerate.");

/* nearest point of a proper triangle to p; 0 (and no point) for a zero-area triangle */
static int triangle_point(v3 p, const double *T, v3 *q) {
    v3 a = V3(T[0], T[1], T[2]), b = V3(T[3], T[4], T[5]), c = V3(T[6], T[7], T[8]);
    v3 n = vcross(vsub(b, a), vsub(c, a));
    if (vdot(n, n) == 0.0) return 0;
    *q = closest_on_triangle(p, a, b, c);
    return 1;
}

static PyObject *py_nearest_on_mesh(PyObject *self, PyObject *args) {
    (void)self;
    PyObject *po;
    double px, py, pz, tol;
    if (!PyArg_ParseTuple(args, "O(ddd)d", &po, &px, &py, &pz, &tol)) return NULL;
    Py_buffer b;
    if (buffer_of(po, &b, 17 * 8, "packed") < 0) return NULL;
    const double *M = (const double *)b.buf;
    int F = (int)(b.len / (17 * 8));
    v3 p = V3(px, py, pz);
    PyObject *ret = NULL, *on = NULL;
    double *lb = (double *)PyMem_Malloc(sizeof(double) * (size_t)(F > 0 ? F : 1));
    if (!lb) { PyErr_NoMemory(); goto done; }
    int k0 = -1;
    for (int f = 0; f < F; ++f) {
        const double *R = M + 17 * f;
        double pl = fabs(R[9] * px + R[10] * py + R[11] * pz - R[12]);
        v3 d = vsub(p, V3(R[13], R[14], R[15]));
        double sp = sqrt(vdot(d, d)) - R[16];
        lb[f] = pl > sp ? pl : sp;
        if (k0 < 0 || lb[f] < lb[k0]) k0 = f;
    }
    /* an upper bound from the most promising proper triangle */
    double ub = INFINITY;
    v3 q;
    if (k0 >= 0 && triangle_point(p, M + 17 * k0, &q)) ub = sqrt(vdot(vsub(q, p), vsub(q, p)));
    else
        for (int f = 0; f < F; ++f)
            if (triangle_point(p, M + 17 * f, &q)) { ub = sqrt(vdot(vsub(q, p), vsub(q, p))); break; }
    double thr = ub + 2.0 * tol + 1e-12 * (1.0 + ub);
    int k = -1;
    double best = INFINITY;
    v3 x = V3(0, 0, 0);
    for (int f = 0; f < F; ++f) {
        if (!(lb[f] <= thr) || !triangle_point(p, M + 17 * f, &q)) continue;
        double d = sqrt(vdot(vsub(q, p), vsub(q, p)));
        if (d < best) { best = d; k = f; x = q; }
    }
    on = PyList_New(0);
    if (!on) goto done;
    double t2 = tol * tol;
    for (int f = 0; f < F && k >= 0; ++f) {
        if (!(lb[f] <= thr) || !triangle_point(p, M + 17 * f, &q)) continue;
        if (vdot(vsub(q, x), vsub(q, x)) <= t2) {
            PyObject *i = PyLong_FromLong(f);
            if (!i || PyList_Append(on, i) < 0) { Py_XDECREF(i); goto done; }
            Py_DECREF(i);
        }
    }
    ret = Py_BuildValue("(i(ddd)dO)", k, x.x, x.y, x.z, best, on);
done:
    Py_XDECREF(on);
    PyMem_Free(lb);
    PyBuffer_Release(&b);
    return ret;
}

static PyMethodDef methods[] = {
    {"nearest_on_mesh", py_nearest_on_mesh, METH_VARARGS, nearest_doc},
    {"search", search, METH_VARARGS, search_doc},
    {"capsule_distance", py_capsule_distance, METH_VARARGS, distance_doc},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_geometry",
    "Compiled conservative advancement of planar capsule fingers against convex parts (see search.py, sweep.py).",
    -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__geometry(void) { return PyModule_Create(&module); }
