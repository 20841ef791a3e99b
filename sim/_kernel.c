/* The force elements of LiftModel.step in C: the same expressions as the Python methods
 * (_wheels, _bushings, _rollers_on_base, _rollers_on_platform, _stowed_stop, _ppd, _friction,
 * _stick_friction, forces.impact_normal_force, forces.friction_coefficient and the terrain's
 * wheel_contacts / point_contact), in the same order of operations, so the results are
 * bit-identical to the Python path (tests/sim/test_kernel.py runs both and compares every
 * recorded bit). Built with -ffp-contract=off so the compiler fuses no multiply-add; the only
 * library calls are sqrt (IEEE, correctly rounded), pow, sin and cos (the same libm CPython's
 * float ** and math module call) and math.hypot, called through Python because CPython's
 * hypot is its own algorithm, not libm's.
 *
 * Why C: the step loop's Python force code cost as much as stepSimulation itself
 * (benchmarks/realtime_factor.py). The Python methods stay the reference and the fallback
 * (SCISSORLIFT_PURE_PYTHON=1, or when this extension is not built).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

typedef struct { double c[3], R[9], v[3], w[3]; } Body;
typedef struct { double fx, fy, fz, tx, ty, tz; } Acc;
typedef struct { double k, e, cmax, depth, mus, mud; } Law;
typedef struct { double pen, n[3], p[3]; } Contact;

#define MAX_SEG 16
#define MAX_PPD 256

typedef struct {
    PyObject_HEAD
    Law wheel, ppd_law, rb, rp;
    double wheel_radius, wheel_local[4][3];
    double dtm_wheel, dtm_roller1, dtm_roller4, friction_stop, roller_stop, v_st, v_tr;
    double stick_k, stick_c_eff;
    double bk[6], bc_rot[3], bc_imp[3], b_inner1[2][3], b_base[2][3];
    double roller_radius, roller1[2][3], track_z, holddown_z, roller4[2][3], underside_z;
    double pin[3], stop_z, stop_k, stop_c;
    /* road: kind 0 plane (normal n), 1 profile */
    int road_kind;
    double road_n[3], road_max_height;
    int nseg, has_yrange;
    double seg[MAX_SEG][7], y0, y1, pts0_z;
    double seg_x0[MAX_SEG], seg_z0[MAX_SEG], seg_x1[MAX_SEG], seg_z1[MAX_SEG];
    int nppd;
    double ppd_pts[MAX_PPD][3], ppd_ext[4];
    PyObject *hypot;
} Kernel;

/* ------------------------------------------------------------------ parsing helpers */
static int get_vec(PyObject *o, double *out, Py_ssize_t n) {
    PyObject *seq = PySequence_Fast(o, "expected a sequence of floats");
    if (!seq) return -1;
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        PyErr_Format(PyExc_ValueError, "expected %zd floats", n);
        Py_DECREF(seq);
        return -1;
    }
    PyObject **items = PySequence_Fast_ITEMS(seq);
    for (Py_ssize_t i = 0; i < n; i++) {
        out[i] = PyFloat_AsDouble(items[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) { Py_DECREF(seq); return -1; }
    }
    Py_DECREF(seq);
    return 0;
}

/* a tuple of floats, the fast path for pybullet's own tuples */
static inline int get_tuple(PyObject *o, double *out, Py_ssize_t n) {
    if (PyTuple_CheckExact(o) && PyTuple_GET_SIZE(o) == n) {
        for (Py_ssize_t i = 0; i < n; i++) {
            PyObject *x = PyTuple_GET_ITEM(o, i);
            if (PyFloat_CheckExact(x)) out[i] = PyFloat_AS_DOUBLE(x);
            else {
                out[i] = PyFloat_AsDouble(x);
                if (out[i] == -1.0 && PyErr_Occurred()) return -1;
            }
        }
        return 0;
    }
    return get_vec(o, out, n);
}

static int get_law(PyObject *o, Law *law) {
    double v[6];
    if (get_vec(o, v, 6) < 0) return -1;
    law->k = v[0]; law->e = v[1]; law->cmax = v[2]; law->depth = v[3];
    law->mus = v[4]; law->mud = v[5];
    return 0;
}

static int get_points(PyObject *o, double (*out)[3], Py_ssize_t n) {
    PyObject *seq = PySequence_Fast(o, "expected a sequence of points");
    if (!seq) return -1;
    if (PySequence_Fast_GET_SIZE(seq) != n) {
        PyErr_Format(PyExc_ValueError, "expected %zd points", n);
        Py_DECREF(seq);
        return -1;
    }
    for (Py_ssize_t i = 0; i < n; i++) {
        if (get_vec(PySequence_Fast_GET_ITEM(seq, i), out[i], 3) < 0) { Py_DECREF(seq); return -1; }
    }
    Py_DECREF(seq);
    return 0;
}

/* ------------------------------------------------------------------ force laws (sim.forces) */
static inline double impact(double pen, double rate, const Law *l, double dtm) {
    double c, s, force;
    if (pen <= 0.0) return 0.0;
    if (pen >= l->depth) c = l->cmax;
    else {
        s = (pen - 0.0) / (l->depth - 0.0);
        c = 0.0 + (l->cmax - 0.0) * s * s * (3.0 - 2.0 * s);
    }
    if (dtm != 0.0) c = c / (1.0 + c * dtm);
    force = l->k * pow(pen, l->e) + c * rate;
    return force > 0.0 ? force : 0.0;
}

static inline double friction_coefficient(double v, double mus, double mud, double vs, double vt) {
    double x0, h0, s;
    if (v < vs) {
        x0 = -vs; h0 = -mus;
        s = (v - x0) / (vs - x0);
        return h0 + (mus - h0) * s * s * (3.0 - 2.0 * s);
    }
    if (v >= vt) return mud;
    s = (v - vs) / (vt - vs);
    return mus + (mud - mus) * s * s * (3.0 - 2.0 * s);
}

/* LiftModel._friction */
static inline void friction(const Kernel *K, const double vt[3], double fn, double mus, double mud,
                            double stop, double out[3]) {
    double vx = vt[0], vy = vt[1], vz = vt[2];
    double speed = sqrt(vx * vx + vy * vy + vz * vz);
    double mu, coulomb, cap, mag;
    if (speed < 1e-12 || fn <= 0.0) { out[0] = out[1] = out[2] = 0.0; return; }
    mu = friction_coefficient(speed, mus, mud, K->v_st, K->v_tr);
    coulomb = mu * fn; cap = stop * speed;
    mag = (cap < coulomb ? cap : coulomb) / speed;
    out[0] = -mag * vx; out[1] = -mag * vy; out[2] = -mag * vz;
}

static inline void add_at(Acc *a, double fx, double fy, double fz, double rx, double ry, double rz) {
    a->fx += fx; a->fy += fy; a->fz += fz;
    a->tx += ry * fz - rz * fy;
    a->ty += rz * fx - rx * fz;
    a->tz += rx * fy - ry * fx;
}

/* Accumulator.add(f, at, cm) */
static inline void add(Acc *a, const double f[3], const double at[3], const double cm[3]) {
    add_at(a, f[0], f[1], f[2], at[0] - cm[0], at[1] - cm[1], at[2] - cm[2]);
}

/* BodyState.point */
static inline void body_point(const Body *b, const double r[3], double p[3], double vp[3]) {
    const double *m = b->R;
    double x = r[0], y = r[1], z = r[2];
    double rx = m[0] * x + m[1] * y + m[2] * z;
    double ry = m[3] * x + m[4] * y + m[5] * z;
    double rz = m[6] * x + m[7] * y + m[8] * z;
    p[0] = b->c[0] + rx; p[1] = b->c[1] + ry; p[2] = b->c[2] + rz;
    vp[0] = b->v[0] + b->w[1] * rz - b->w[2] * ry;
    vp[1] = b->v[1] + b->w[2] * rx - b->w[0] * rz;
    vp[2] = b->v[2] + b->w[0] * ry - b->w[1] * rx;
}

/* ------------------------------------------------------------------ terrain (sim.terrain) */
static int py_hypot(const Kernel *K, double a, double b, double *out) {
    PyObject *args[2], *r;
    args[0] = PyFloat_FromDouble(a);
    args[1] = PyFloat_FromDouble(b);
    if (!args[0] || !args[1]) { Py_XDECREF(args[0]); Py_XDECREF(args[1]); return -1; }
    r = PyObject_Vectorcall(K->hypot, args, 2, NULL);
    Py_DECREF(args[0]); Py_DECREF(args[1]);
    if (!r) return -1;
    *out = PyFloat_AsDouble(r);
    Py_DECREF(r);
    return 0;
}

/* Profile._near: per segment its closest point closer than bound, shared vertices once */
static int profile_near(const Kernel *K, double cx, double cz, double bound, double found[][3],
                        int *nfound) {
    int n = 0;
    for (int i = 0; i < K->nseg; i++) {
        const double *s = K->seg[i];
        double x0 = s[0], z0 = s[1], ex = s[2], ez = s[3], ll = s[4], lo = s[5], hi = s[6];
        double t, qx, qz, d;
        int dup = 0;
        if (lo - cx >= bound || cx - hi >= bound) continue;
        if (ll == 0) t = 0.0;
        else {
            t = ((cx - x0) * ex + (cz - z0) * ez) / ll;
            t = t < 1.0 ? t : 1.0;
            t = t > 0.0 ? t : 0.0;
        }
        qx = x0 + t * ex; qz = z0 + t * ez;
        if (py_hypot(K, cx - qx, cz - qz, &d) < 0) return -1;
        if (d >= bound) continue;
        for (int j = 0; j < n; j++) {
            if (fabs(found[j][0] - qx) < 1e-9 && fabs(found[j][1] - qz) < 1e-9) { dup = 1; break; }
        }
        if (!dup) { found[n][0] = qx; found[n][1] = qz; found[n][2] = d; n++; }
    }
    *nfound = n;
    return 0;
}

/* terrain.wheel_contacts(centre, axle, r): number of contacts, or -1 on error */
static int wheel_contacts(const Kernel *K, const double c[3], const double axle[3], double r,
                          Contact out[MAX_SEG]) {
    if (K->road_kind == 0) {
        const double *n = K->road_n;
        double ndota = n[0] * axle[0] + n[1] * axle[1] + n[2] * axle[2];
        double dx = n[0] - ndota * axle[0], dy = n[1] - ndota * axle[1], dz = n[2] - ndota * axle[2];
        double norm = sqrt(dx * dx + dy * dy + dz * dz), px, py, pz, pen;
        if (norm < 1e-12) return 0;
        px = c[0] - r * dx / norm; py = c[1] - r * dy / norm; pz = c[2] - r * dz / norm;
        pen = -(n[0] * px + n[1] * py + n[2] * pz);
        if (!(pen > 0.0)) return 0;
        out[0].pen = pen;
        out[0].n[0] = n[0]; out[0].n[1] = n[1]; out[0].n[2] = n[2];
        out[0].p[0] = px; out[0].p[1] = py; out[0].p[2] = pz;
        return 1;
    } else {
        double cx = c[0], cy = c[1], cz = c[2];
        double found[MAX_SEG][3];
        int nf, k = 0;
        if (K->has_yrange && !(K->y0 <= cy && cy <= K->y1)) {
            double pen = r - cz;
            if (!(pen > 0)) return 0;
            out[0].pen = pen;
            out[0].n[0] = 0.0; out[0].n[1] = 0.0; out[0].n[2] = 1.0;
            out[0].p[0] = cx; out[0].p[1] = cy; out[0].p[2] = 0.0;
            return 1;
        }
        if (profile_near(K, cx, cz, r, found, &nf) < 0) return -1;
        for (int i = 0; i < nf; i++) {
            double qx = found[i][0], qz = found[i][1], d = found[i][2];
            if (d >= 1e-12) {
                out[k].pen = r - d;
                out[k].n[0] = (cx - qx) / d; out[k].n[1] = 0.0; out[k].n[2] = (cz - qz) / d;
                out[k].p[0] = qx; out[k].p[1] = cy; out[k].p[2] = qz;
                k++;
            }
        }
        return k;
    }
}

/* terrain.point_contact(p): 1 on contact, 0 none, -1 error */
static int point_contact(const Kernel *K, const double p[3], Contact *out) {
    if (K->road_kind == 0) {
        const double *n = K->road_n;
        double pen = -(n[0] * p[0] + n[1] * p[1] + n[2] * p[2]);
        if (!(pen > 0.0)) return 0;
        out->pen = pen;
        for (int i = 0; i < 3; i++) { out->n[i] = n[i]; out->p[i] = p[i]; }
        return 1;
    } else {
        double surface, found[MAX_SEG][3], qx, qz, d;
        int nf, best;
        if (K->has_yrange && !(K->y0 <= p[1] && p[1] <= K->y1)) {
            double pen = -p[2];
            if (!(pen > 0)) return 0;
            out->pen = pen;
            out->n[0] = 0.0; out->n[1] = 0.0; out->n[2] = 1.0;
            for (int i = 0; i < 3; i++) out->p[i] = p[i];
            return 1;
        }
        /* Profile.height */
        surface = K->pts0_z;
        for (int i = 0; i < K->nseg; i++) {
            double x0 = K->seg_x0[i], z0 = K->seg_z0[i], x1 = K->seg_x1[i], z1 = K->seg_z1[i];
            if (x0 <= p[0] && p[0] <= x1 && x1 > x0)
                surface = z0 + (z1 - z0) * (p[0] - x0) / (x1 - x0);
        }
        if (p[2] >= surface) return 0;
        if (profile_near(K, p[0], p[2], INFINITY, found, &nf) < 0) return -1;
        if (nf == 0) return 0; /* Python's min() of nothing raises; cannot happen inside the solid */
        best = 0;
        for (int i = 1; i < nf; i++) if (found[i][2] < found[best][2]) best = i;
        qx = found[best][0]; qz = found[best][1]; d = found[best][2];
        if (d < 1e-12) return 0;
        out->pen = d;
        out->n[0] = (qx - p[0]) / d; out->n[1] = 0.0; out->n[2] = (qz - p[2]) / d;
        for (int i = 0; i < 3; i++) out->p[i] = p[i];
        return 1;
    }
}

/* ------------------------------------------------------------------ the elements */
/* LiftModel._stick_friction; anchors is model.stick_anchor (a list of None or 3-tuples) */
static int stick_friction(const Kernel *K, PyObject *anchors, int i, const double pt[3],
                          const double vt[3], const double n[3], double fn, double mu,
                          double f[3]) {
    double k = K->stick_k, c_eff = K->stick_c_eff, anchor[3], u[3], un, mag, limit;
    PyObject *a = PyList_GET_ITEM(anchors, i), *t;
    int changed = 0;
    if (a == Py_None) { anchor[0] = pt[0]; anchor[1] = pt[1]; anchor[2] = pt[2]; changed = 1; }
    else if (get_tuple(a, anchor, 3) < 0) return -1;
    u[0] = pt[0] - anchor[0]; u[1] = pt[1] - anchor[1]; u[2] = pt[2] - anchor[2];
    un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
    u[0] = u[0] - un * n[0]; u[1] = u[1] - un * n[1]; u[2] = u[2] - un * n[2];
    for (int j = 0; j < 3; j++) f[j] = -k * u[j] - c_eff * vt[j];
    mag = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    limit = mu * fn;
    if (mag > limit && limit > 0.0) {
        double s = limit / mag, ue[3];
        f[0] = f[0] * s; f[1] = f[1] * s; f[2] = f[2] * s;
        for (int j = 0; j < 3; j++) ue[j] = -f[j] / k;
        anchor[0] = pt[0] - ue[0]; anchor[1] = pt[1] - ue[1]; anchor[2] = pt[2] - ue[2];
        changed = 1;
    }
    if (changed) {
        t = Py_BuildValue("(ddd)", anchor[0], anchor[1], anchor[2]);
        if (!t) return -1;
        PyList_SetItem(anchors, i, t); /* steals t */
    }
    return 0;
}

/* LiftModel._wheels; returns 1 when the drive released this step, 0 otherwise, -1 on error */
static int wheels(const Kernel *K, const Body *base, Acc *acc, PyObject *anchors, int drive_mode,
                  double drive_force, double wf[4]) {
    const Law *law = &K->wheel;
    double r = K->wheel_radius, dtm = K->dtm_wheel;
    const double *R = base->R;
    double cx = base->c[0], cy = base->c[1], cz = base->c[2];
    double vx = base->v[0], vy = base->v[1], vz = base->v[2];
    double wx = base->w[0], wy = base->w[1], wz = base->w[2];
    double axle[3] = {R[1], R[4], R[7]};
    double offsets[4][3];
    int stick = K->stick_k > 0.0;
    Contact contacts[MAX_SEG];
    for (int i = 0; i < 4; i++) {
        double x = K->wheel_local[i][0], y = K->wheel_local[i][1], z = K->wheel_local[i][2];
        double ox = R[0] * x + R[1] * y + R[2] * z;
        double oy = R[3] * x + R[4] * y + R[5] * z;
        double oz = R[6] * x + R[7] * y + R[8] * z;
        double centre[3] = {cx + ox, cy + oy, cz + oz}, total = 0.0;
        int nc;
        offsets[i][0] = ox; offsets[i][1] = oy; offsets[i][2] = oz;
        nc = wheel_contacts(K, centre, axle, r, contacts);
        if (nc < 0) return -1;
        for (int j = 0; j < nc; j++) {
            const double *n = contacts[j].n, *pt = contacts[j].p;
            double nx = n[0], ny = n[1], nz = n[2];
            double rx = pt[0] - cx, ry = pt[1] - cy, rz = pt[2] - cz;
            double ux = vx + wy * rz - wz * ry;
            double uy = vy + wz * rx - wx * rz;
            double uz = vz + wx * ry - wy * rx;
            double vn = ux * nx + uy * ny + uz * nz;
            double fn = impact(contacts[j].pen, -vn, law, dtm), vt[3], ft[3];
            total += fn;
            vt[0] = ux - vn * nx; vt[1] = uy - vn * ny; vt[2] = uz - vn * nz;
            if (stick && j == 0) {
                if (stick_friction(K, anchors, i, pt, vt, n, fn, law->mus, ft) < 0) return -1;
            } else {
                friction(K, vt, fn, law->mus, law->mud, K->friction_stop, ft);
            }
            add_at(acc, fn * nx + ft[0], fn * ny + ft[1], fn * nz + ft[2], rx, ry, rz);
        }
        wf[i] = total;
    }
    if (stick) {
        for (int i = 0; i < 4; i++) {
            if (wf[i] == 0.0) {
                Py_INCREF(Py_None);
                PyList_SetItem(anchors, i, Py_None);
            }
        }
    }
    if (drive_mode == 0) return 0;
    {
        int left = wf[0] > 0.0, right = wf[1] > 0.0;
        if (drive_mode == 2 && !(left && right)) return 1;
        if (left || right) {
            double share = drive_force / (double)(left + right);
            int touching[2] = {left, right};
            for (int i = 0; i < 2; i++) {
                if (touching[i])
                    add_at(acc, share, 0.0, 0.0, offsets[i][0], offsets[i][1], offsets[i][2] - r);
            }
        }
    }
    return 0;
}

static void bushings(const Kernel *K, const Body *base, const Body *in1, Acc *acc_b, Acc *acc_i) {
    double kx = K->bk[0], ky = K->bk[1], kz = K->bk[2], ka = K->bk[3], kb = K->bk[4], kc = K->bk[5];
    double ca = K->bc_rot[0], cb = K->bc_rot[1], cc = K->bc_rot[2];
    double cex = K->bc_imp[0], cey = K->bc_imp[1], cez = K->bc_imp[2];
    const double *B = base->R, *I = in1->R;
    double b00 = B[0], b01 = B[1], b02 = B[2], b10 = B[3], b11 = B[4], b12 = B[5], b20 = B[6],
           b21 = B[7], b22 = B[8];
    double i00 = I[0], i01 = I[1], i02 = I[2], i10 = I[3], i11 = I[4], i12 = I[5], i20 = I[6],
           i21 = I[7], i22 = I[8];
    double bcx = base->c[0], bcy = base->c[1], bcz = base->c[2];
    double bvx = base->v[0], bvy = base->v[1], bvz = base->v[2];
    double bwx = base->w[0], bwy = base->w[1], bwz = base->w[2];
    double icx = in1->c[0], icy = in1->c[1], icz = in1->c[2];
    double ivx = in1->v[0], ivy = in1->v[1], ivz = in1->v[2];
    double iwx = in1->w[0], iwy = in1->w[1], iwz = in1->w[2];
    double ax = 0.5 * ((b02 * i01 + b12 * i11 + b22 * i21) - (b01 * i02 + b11 * i12 + b21 * i22));
    double ay = 0.5 * ((b00 * i02 + b10 * i12 + b20 * i22) - (b02 * i00 + b12 * i10 + b22 * i20));
    double az = 0.5 * ((b01 * i00 + b11 * i10 + b21 * i20) - (b00 * i01 + b10 * i11 + b20 * i21));
    double dwx = iwx - bwx, dwy = iwy - bwy, dwz = iwz - bwz;
    double tlx = -ka * ax - ca * (b00 * dwx + b10 * dwy + b20 * dwz);
    double tly = -kb * ay - cb * (b01 * dwx + b11 * dwy + b21 * dwz);
    double tlz = -kc * az - cc * (b02 * dwx + b12 * dwy + b22 * dwz);
    double tx, ty, tz;
    for (int k = 0; k < 2; k++) {
        double x = K->b_inner1[k][0], y = K->b_inner1[k][1], z = K->b_inner1[k][2];
        double u = K->b_base[k][0], v = K->b_base[k][1], w = K->b_base[k][2];
        double rx = i00 * x + i01 * y + i02 * z;
        double ry = i10 * x + i11 * y + i12 * z;
        double rz = i20 * x + i21 * y + i22 * z;
        double pix = icx + rx, piy = icy + ry, piz = icz + rz;
        double vix = ivx + iwy * rz - iwz * ry;
        double viy = ivy + iwz * rx - iwx * rz;
        double viz = ivz + iwx * ry - iwy * rx;
        double dx, dy, dz, ux, uy, uz, flx, fly, flz, fx, fy, fz;
        rx = b00 * u + b01 * v + b02 * w;
        ry = b10 * u + b11 * v + b12 * w;
        rz = b20 * u + b21 * v + b22 * w;
        dx = pix - (bcx + rx); dy = piy - (bcy + ry); dz = piz - (bcz + rz);
        ux = vix - (bvx + bwy * rz - bwz * ry);
        uy = viy - (bvy + bwz * rx - bwx * rz);
        uz = viz - (bvz + bwx * ry - bwy * rx);
        flx = -kx * (b00 * dx + b10 * dy + b20 * dz) - cex * (b00 * ux + b10 * uy + b20 * uz);
        fly = -ky * (b01 * dx + b11 * dy + b21 * dz) - cey * (b01 * ux + b11 * uy + b21 * uz);
        flz = -kz * (b02 * dx + b12 * dy + b22 * dz) - cez * (b02 * ux + b12 * uy + b22 * uz);
        fx = b00 * flx + b01 * fly + b02 * flz;
        fy = b10 * flx + b11 * fly + b12 * flz;
        fz = b20 * flx + b21 * fly + b22 * flz;
        add_at(acc_i, fx, fy, fz, pix - icx, piy - icy, piz - icz);
        add_at(acc_b, -fx, -fy, -fz, pix - bcx, piy - bcy, piz - bcz);
    }
    tx = b00 * tlx + b01 * tly + b02 * tlz;
    ty = b10 * tlx + b11 * tly + b12 * tlz;
    tz = b20 * tlx + b21 * tly + b22 * tlz;
    acc_i->tx += 2 * tx; acc_i->ty += 2 * ty; acc_i->tz += 2 * tz;
    acc_b->tx -= 2 * tx; acc_b->ty -= 2 * ty; acc_b->tz -= 2 * tz;
}

static void rollers_on_base(const Kernel *K, const Body *base, const Body *o1, Acc *acc_b,
                            Acc *acc_o) {
    const Law *law = &K->rb;
    double rr = K->roller_radius;
    const double *B = base->R, *o = o1->R;
    double b00 = B[0], b01 = B[1], b02 = B[2], b10 = B[3], b11 = B[4], b12 = B[5], b20 = B[6],
           b21 = B[7], b22 = B[8];
    double bcx = base->c[0], bcy = base->c[1], bcz = base->c[2];
    double bvx = base->v[0], bvy = base->v[1], bvz = base->v[2];
    double bwx = base->w[0], bwy = base->w[1], bwz = base->w[2];
    double ocx = o1->c[0], ocy = o1->c[1], ocz = o1->c[2];
    double ovx = o1->v[0], ovy = o1->v[1], ovz = o1->v[2];
    double owx = o1->w[0], owy = o1->w[1], owz = o1->w[2];
    for (int k = 0; k < 2; k++) {
        double x = K->roller1[k][0], y = K->roller1[k][1], z = K->roller1[k][2];
        double rx = o[0] * x + o[1] * y + o[2] * z;
        double ry = o[3] * x + o[4] * y + o[5] * z;
        double rz = o[6] * x + o[7] * y + o[8] * z;
        double rcx = ocx + rx, rcy = ocy + ry, rcz = ocz + rz;
        double qx = rcx - bcx, qy = rcy - bcy, qz = rcz - bcz;
        double h = b02 * qx + b12 * qy + b22 * qz;
        double pen_down = K->track_z - (h - rr);
        double pen_up = (h + rr) - K->holddown_z;
        double ux, uy, uz, vrx, vry, vrz, fn, vt[3], ft[3], fx, fy, fz;
        if (!(pen_down > 0.0 || pen_up > 0.0)) continue;
        ux = (ovx + owy * rz - owz * ry) - (bvx + bwy * qz - bwz * qy);
        uy = (ovy + owz * rx - owx * rz) - (bvy + bwz * qx - bwx * qz);
        uz = (ovz + owx * ry - owy * rx) - (bvz + bwx * qy - bwy * qx);
        vrx = b00 * ux + b10 * uy + b20 * uz;
        vry = b01 * ux + b11 * uy + b21 * uz;
        vrz = b02 * ux + b12 * uy + b22 * uz;
        if (pen_down > 0.0) fn = impact(pen_down, -vrz, law, K->dtm_roller1);
        else fn = -impact(pen_up, vrz, law, K->dtm_roller1);
        vt[0] = vrx; vt[1] = vry; vt[2] = 0.0;
        friction(K, vt, fabs(fn), law->mus, law->mud, K->roller_stop, ft);
        fx = b00 * ft[0] + b01 * ft[1] + b02 * fn;
        fy = b10 * ft[0] + b11 * ft[1] + b12 * fn;
        fz = b20 * ft[0] + b21 * ft[1] + b22 * fn;
        add_at(acc_o, fx, fy, fz, rcx - ocx, rcy - ocy, rcz - ocz);
        add_at(acc_b, -fx, -fy, -fz, qx, qy, qz);
    }
}

static void rollers_on_platform(const Kernel *K, const Body *plat, const Body *o4, Acc *acc_p,
                                Acc *acc_o) {
    const Law *law = &K->rp;
    double rr = K->roller_radius;
    const double *P = plat->R, *o = o4->R;
    double p00 = P[0], p01 = P[1], p02 = P[2], p10 = P[3], p11 = P[4], p12 = P[5], p20 = P[6],
           p21 = P[7], p22 = P[8];
    double pcx = plat->c[0], pcy = plat->c[1], pcz = plat->c[2];
    double pvx = plat->v[0], pvy = plat->v[1], pvz = plat->v[2];
    double pwx = plat->w[0], pwy = plat->w[1], pwz = plat->w[2];
    double ocx = o4->c[0], ocy = o4->c[1], ocz = o4->c[2];
    double ovx = o4->v[0], ovy = o4->v[1], ovz = o4->v[2];
    double owx = o4->w[0], owy = o4->w[1], owz = o4->w[2];
    for (int k = 0; k < 2; k++) {
        double x = K->roller4[k][0], y = K->roller4[k][1], z = K->roller4[k][2];
        double rx = o[0] * x + o[1] * y + o[2] * z;
        double ry = o[3] * x + o[4] * y + o[5] * z;
        double rz = o[6] * x + o[7] * y + o[8] * z;
        double rcx = ocx + rx, rcy = ocy + ry, rcz = ocz + rz;
        double qx = rcx - pcx, qy = rcy - pcy, qz = rcz - pcz;
        double pen = ((p02 * qx + p12 * qy + p22 * qz) + rr) - K->underside_z;
        double ux, uy, uz, vrx, vry, vrz, fn, vt[3], ft[3], fx, fy, fz;
        if (pen <= 0.0) continue;
        ux = (ovx + owy * rz - owz * ry) - (pvx + pwy * qz - pwz * qy);
        uy = (ovy + owz * rx - owx * rz) - (pvy + pwz * qx - pwx * qz);
        uz = (ovz + owx * ry - owy * rx) - (pvz + pwx * qy - pwy * qx);
        vrx = p00 * ux + p10 * uy + p20 * uz;
        vry = p01 * ux + p11 * uy + p21 * uz;
        vrz = p02 * ux + p12 * uy + p22 * uz;
        fn = impact(pen, vrz, law, K->dtm_roller4);
        vt[0] = vrx; vt[1] = vry; vt[2] = 0.0;
        friction(K, vt, fn, law->mus, law->mud, K->roller_stop, ft);
        fx = p00 * ft[0] + p01 * ft[1] + p02 * -fn;
        fy = p10 * ft[0] + p11 * ft[1] + p12 * -fn;
        fz = p20 * ft[0] + p21 * ft[1] + p22 * -fn;
        add_at(acc_o, fx, fy, fz, rcx - ocx, rcy - ocy, rcz - ocz);
        add_at(acc_p, -fx, -fy, -fz, qx, qy, qz);
    }
}

static void stowed_stop(const Kernel *K, const Body *base, const Body *plat, Acc *acc_b,
                        Acc *acc_p) {
    double x = K->pin[0], y = K->pin[1], z = K->pin[2];
    const double *R = plat->R, *c = plat->c, *bR = base->R, *bc = base->c;
    double qx = (c[0] + (R[0] * x + R[1] * y + R[2] * z)) - bc[0];
    double qy = (c[1] + (R[3] * x + R[4] * y + R[5] * z)) - bc[1];
    double qz = (c[2] + (R[6] * x + R[7] * y + R[8] * z)) - bc[2];
    double pen = K->stop_z - (bR[2] * qx + bR[5] * qy + bR[8] * qz);
    double pp[3], vp[3], rel[3], vb[3], d[3], vz, fn, f[3], nf[3];
    const double *w, *v;
    if (pen <= 0.0) return;
    body_point(plat, K->pin, pp, vp);
    rel[0] = pp[0] - bc[0]; rel[1] = pp[1] - bc[1]; rel[2] = pp[2] - bc[2];
    w = base->w; v = base->v; /* LiftModel._point_velocity */
    vb[0] = v[0] + w[1] * rel[2] - w[2] * rel[1];
    vb[1] = v[1] + w[2] * rel[0] - w[0] * rel[2];
    vb[2] = v[2] + w[0] * rel[1] - w[1] * rel[0];
    d[0] = vp[0] - vb[0]; d[1] = vp[1] - vb[1]; d[2] = vp[2] - vb[2];
    vz = bR[2] * d[0] + bR[5] * d[1] + bR[8] * d[2]; /* mul_t(R, d)[2] */
    fn = K->stop_k * pen - K->stop_c * vz;
    fn = fn > 0.0 ? fn : 0.0; /* max(0.0, fn) */
    f[0] = bR[0] * 0.0 + bR[1] * 0.0 + bR[2] * fn; /* mul(R, (0, 0, fn)) */
    f[1] = bR[3] * 0.0 + bR[4] * 0.0 + bR[5] * fn;
    f[2] = bR[6] * 0.0 + bR[7] * 0.0 + bR[8] * fn;
    add(acc_p, f, pp, plat->c);
    nf[0] = -f[0]; nf[1] = -f[1]; nf[2] = -f[2];
    add(acc_b, nf, pp, base->c);
}

static int ppd(const Kernel *K, const Body *base, Acc *acc) {
    const double *R = base->R, *c = base->c;
    double top = K->road_max_height + 1e-9;
    double ext_x = K->ppd_ext[0], ext_y = K->ppd_ext[1], z_lo = K->ppd_ext[2], z_hi = K->ppd_ext[3];
    double a = R[8] * z_lo, b = R[8] * z_hi;
    double lowest = c[2] - fabs(R[6]) * ext_x - fabs(R[7]) * ext_y + (b < a ? b : a);
    const Law *law = &K->ppd_law;
    if (lowest > top) return 0;
    for (int i = 0; i < K->nppd; i++) {
        const double *local = K->ppd_pts[i];
        double x = local[0], y = local[1], z = local[2], pt[3], vp[3], vn, fn, vt[3], ft[3], f[3];
        Contact ct;
        int hit;
        if (c[2] + (R[6] * x + R[7] * y + R[8] * z) > top) continue;
        body_point(base, local, pt, vp);
        hit = point_contact(K, pt, &ct);
        if (hit < 0) return -1;
        if (!hit || ct.pen <= 0.0) continue;
        vn = vp[0] * ct.n[0] + vp[1] * ct.n[1] + vp[2] * ct.n[2];
        fn = impact(ct.pen, -vn, law, K->dtm_wheel);
        vt[0] = vp[0] - vn * ct.n[0]; vt[1] = vp[1] - vn * ct.n[1]; vt[2] = vp[2] - vn * ct.n[2];
        friction(K, vt, fn, law->mus, law->mud, K->friction_stop, ft);
        f[0] = fn * ct.n[0] + ft[0]; f[1] = fn * ct.n[1] + ft[1]; f[2] = fn * ct.n[2] + ft[2];
        add(acc, f, pt, base->c);
    }
    return 0;
}

/* ------------------------------------------------------------------ the Python type */
static int get_body(PyObject *const *a, Body *b) {
    if (get_tuple(a[0], b->c, 3) < 0 || get_tuple(a[1], b->R, 9) < 0 ||
        get_tuple(a[2], b->v, 3) < 0 || get_tuple(a[3], b->w, 3) < 0)
        return -1;
    return 0;
}

static PyObject *acc_tuples(const Acc *a) {
    return Py_BuildValue("(ddd)(ddd)", a->fx, a->fy, a->fz, a->tx, a->ty, a->tz);
}

/* forces(base c, R, v, w, inner1 c, R, v, w, outer1 ..., outer4 ..., platform ...,
 *        stick_anchor list, wheel_forces list, drive_mode, drive_force)
 * -> ((f, t) of base, inner1, outer1, outer4, platform; drive_released)
 * drive_mode: 0 no drive (or released), 1 driven, 2 driven, released once a front wheel lifts */
static PyObject *Kernel_forces(Kernel *K, PyObject *const *args, Py_ssize_t nargs) {
    Body base, in1, o1, o4, pl;
    Acc ab = {0}, ai = {0}, a1 = {0}, a4 = {0}, ap = {0};
    PyObject *anchors, *wf_list, *res;
    double wf[4], drive_force;
    long drive_mode;
    int released;
    if (nargs != 24) {
        PyErr_SetString(PyExc_TypeError, "forces() takes 24 positional arguments");
        return NULL;
    }
    if (get_body(args, &base) < 0 || get_body(args + 4, &in1) < 0 || get_body(args + 8, &o1) < 0 ||
        get_body(args + 12, &o4) < 0 || get_body(args + 16, &pl) < 0)
        return NULL;
    anchors = args[20];
    wf_list = args[21];
    if (!PyList_CheckExact(anchors) || PyList_GET_SIZE(anchors) != 4 ||
        !PyList_CheckExact(wf_list) || PyList_GET_SIZE(wf_list) != 4) {
        PyErr_SetString(PyExc_TypeError, "stick_anchor and wheel_forces must be lists of 4");
        return NULL;
    }
    drive_mode = PyLong_AsLong(args[22]);
    drive_force = PyFloat_AsDouble(args[23]);
    if (PyErr_Occurred()) return NULL;

    released = wheels(K, &base, &ab, anchors, (int)drive_mode, drive_force, wf);
    if (released < 0) return NULL;
    for (int i = 0; i < 4; i++) {
        PyObject *x = PyFloat_FromDouble(wf[i]);
        if (!x) return NULL;
        PyList_SetItem(wf_list, i, x);
    }
    bushings(K, &base, &in1, &ab, &ai);
    rollers_on_base(K, &base, &o1, &ab, &a1);
    rollers_on_platform(K, &pl, &o4, &ap, &a4);
    stowed_stop(K, &base, &pl, &ab, &ap);
    if (K->nppd && ppd(K, &base, &ab) < 0) return NULL;

    res = PyTuple_New(6);
    if (!res) return NULL;
    PyTuple_SET_ITEM(res, 0, acc_tuples(&ab));
    PyTuple_SET_ITEM(res, 1, acc_tuples(&ai));
    PyTuple_SET_ITEM(res, 2, acc_tuples(&a1));
    PyTuple_SET_ITEM(res, 3, acc_tuples(&a4));
    PyTuple_SET_ITEM(res, 4, acc_tuples(&ap));
    PyTuple_SET_ITEM(res, 5, PyBool_FromLong(released));
    for (int i = 0; i < 5; i++) if (!PyTuple_GET_ITEM(res, i)) { Py_DECREF(res); return NULL; }
    return res;
}

/* set_ppd(points, (ext_x, ext_y, z_lo, z_hi)) */
static PyObject *Kernel_set_ppd(Kernel *K, PyObject *args) {
    PyObject *pts, *ext;
    Py_ssize_t n;
    if (!PyArg_ParseTuple(args, "OO", &pts, &ext)) return NULL;
    n = PySequence_Length(pts);
    if (n < 0) return NULL;
    if (n > MAX_PPD) { PyErr_Format(PyExc_ValueError, "at most %d device points", MAX_PPD); return NULL; }
    if (get_points(pts, K->ppd_pts, n) < 0 || get_vec(ext, K->ppd_ext, 4) < 0) return NULL;
    K->nppd = (int)n;
    Py_RETURN_NONE;
}

static int set_road(Kernel *K, PyObject *road) {
    /* ("plane", (nx, ny, nz), max_height) or ("profile", segments7, seg_endpoints4, first_z,
     *  y_range or None, max_height) */
    const char *kind;
    PyObject *a, *b, *yr;
    if (!PyTuple_Check(road) || PyTuple_GET_SIZE(road) < 1) {
        PyErr_SetString(PyExc_TypeError, "road must be a tuple (kind, ...)");
        return -1;
    }
    kind = PyUnicode_AsUTF8(PyTuple_GET_ITEM(road, 0));
    if (!kind) return -1;
    if (strcmp(kind, "plane") == 0) {
        K->road_kind = 0;
        if (!PyArg_ParseTuple(road, "sOd", &kind, &a, &K->road_max_height)) return -1;
        return get_vec(a, K->road_n, 3);
    }
    if (strcmp(kind, "profile") == 0) {
        Py_ssize_t n;
        double first_z;
        K->road_kind = 1;
        if (!PyArg_ParseTuple(road, "sOOdOd", &kind, &a, &b, &first_z, &yr, &K->road_max_height))
            return -1;
        n = PySequence_Length(a);
        if (n < 0) return -1;
        if (n > MAX_SEG) { PyErr_Format(PyExc_ValueError, "at most %d segments", MAX_SEG); return -1; }
        K->nseg = (int)n;
        K->pts0_z = first_z;
        for (Py_ssize_t i = 0; i < n; i++) {
            double e4[4];
            PyObject *si = PySequence_GetItem(a, i), *ei = PySequence_GetItem(b, i);
            int bad = !si || !ei || get_vec(si, K->seg[i], 7) < 0 || get_vec(ei, e4, 4) < 0;
            Py_XDECREF(si); Py_XDECREF(ei);
            if (bad) return -1;
            K->seg_x0[i] = e4[0]; K->seg_z0[i] = e4[1]; K->seg_x1[i] = e4[2]; K->seg_z1[i] = e4[3];
        }
        if (yr == Py_None) K->has_yrange = 0;
        else {
            double r2[2];
            if (get_vec(yr, r2, 2) < 0) return -1;
            K->has_yrange = 1; K->y0 = r2[0]; K->y1 = r2[1];
        }
        return 0;
    }
    PyErr_Format(PyExc_ValueError, "unknown road kind %s", kind);
    return -1;
}

/* Kernel(config dict): see sim.model.LiftModel._kernel_config */
static int Kernel_init(Kernel *K, PyObject *args, PyObject *kw) {
    PyObject *cfg, *o, *math;
    double v[6];
    if (!PyArg_ParseTuple(args, "O!", &PyDict_Type, &cfg)) return -1;
#define ITEM(name) (o = PyDict_GetItemString(cfg, name)) == NULL ? \
    (PyErr_Format(PyExc_KeyError, "kernel config lacks %s", name), -1) : 0
#define FLOAT(name, dst) do { if (ITEM(name) < 0) return -1; dst = PyFloat_AsDouble(o); \
    if (dst == -1.0 && PyErr_Occurred()) return -1; } while (0)
#define VEC(name, dst, n) do { if (ITEM(name) < 0 || get_vec(o, dst, n) < 0) return -1; } while (0)
#define POINTS(name, dst, n) do { if (ITEM(name) < 0 || get_points(o, dst, n) < 0) return -1; } while (0)
#define LAW(name, dst) do { if (ITEM(name) < 0 || get_law(o, &dst) < 0) return -1; } while (0)
    LAW("wheel_law", K->wheel);
    LAW("ppd_law", K->ppd_law);
    LAW("roller_base_law", K->rb);
    LAW("roller_platform_law", K->rp);
    FLOAT("wheel_radius", K->wheel_radius);
    POINTS("wheel_local", K->wheel_local, 4);
    FLOAT("dtm_wheel", K->dtm_wheel);
    FLOAT("dtm_roller1", K->dtm_roller1);
    FLOAT("dtm_roller4", K->dtm_roller4);
    FLOAT("friction_stop", K->friction_stop);
    FLOAT("roller_stop", K->roller_stop);
    FLOAT("v_stiction", K->v_st);
    FLOAT("v_transition", K->v_tr);
    FLOAT("stick_k", K->stick_k);
    FLOAT("stick_c_eff", K->stick_c_eff);
    VEC("bushing_k", K->bk, 6);
    VEC("bushing_c", v, 6);
    K->bc_rot[0] = v[3]; K->bc_rot[1] = v[4]; K->bc_rot[2] = v[5];
    VEC("bushing_c_implicit", K->bc_imp, 3);
    POINTS("bushing_inner1", K->b_inner1, 2);
    POINTS("bushing_base", K->b_base, 2);
    FLOAT("roller_radius", K->roller_radius);
    POINTS("roller1_local", K->roller1, 2);
    FLOAT("track_z_base", K->track_z);
    FLOAT("holddown_z_base", K->holddown_z);
    POINTS("roller4_local", K->roller4, 2);
    FLOAT("underside_z_platform", K->underside_z);
    VEC("platform_pin_local", K->pin, 3);
    FLOAT("stop_z_base", K->stop_z);
    FLOAT("stop_k", K->stop_k);
    FLOAT("stop_c", K->stop_c);
    if (ITEM("road") < 0 || set_road(K, o) < 0) return -1;
#undef ITEM
#undef FLOAT
#undef VEC
#undef POINTS
#undef LAW
    K->nppd = 0;
    math = PyImport_ImportModule("math");
    if (!math) return -1;
    Py_XDECREF(K->hypot);
    K->hypot = PyObject_GetAttrString(math, "hypot");
    Py_DECREF(math);
    return K->hypot ? 0 : -1;
}

static void Kernel_dealloc(Kernel *K) {
    Py_XDECREF(K->hypot);
    Py_TYPE(K)->tp_free((PyObject *)K);
}

static PyMethodDef Kernel_methods[] = {
    {"forces", (PyCFunction)(void (*)(void))Kernel_forces, METH_FASTCALL,
     "The step's force elements: the five bodies' (force, torque) and whether the drive released."},
    {"set_ppd", (PyCFunction)Kernel_set_ppd, METH_VARARGS,
     "Set the pothole protection device's points and their extent."},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "sim._kernel.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "LiftModel's force elements in C, bit-identical to the Python methods.",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Kernel_init,
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_methods = Kernel_methods,
};

static struct PyModuleDef kernel_module = {
    PyModuleDef_HEAD_INIT, "sim._kernel", "LiftModel's force elements in C.", -1, NULL,
};

PyMODINIT_FUNC PyInit__kernel(void) {
    PyObject *m;
    if (PyType_Ready(&KernelType) < 0) return NULL;
    m = PyModule_Create(&kernel_module);
    if (!m) return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
