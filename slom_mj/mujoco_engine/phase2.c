/* The MuJoCo engine's flight at C speed: its tracked steps (the deadbeat leg force and the
 * wheel torque of each step, flight.py's Stepper.tracked_step), the touchdown prediction,
 * flight phase 3, the pinned stance's step loop and the whole pinned stride, each in the
 * same floating-point operations and order as its Python path, so the two give
 * bit-identical strides.
 *
 * A tracked step is mj_step1 and mj_step2 with the control computed between them: the
 * wheel torque, and the leg force that puts the leg coordinate on its target after the
 * step (through the inverse inertia from mj_solveM).  With the velocity correction on
 * (the pinned mode), mj_step1's velocity stage is evaluated at the velocity of the step's
 * own time, v + dt/2 a (MuJoCo's stored velocity is half a step behind; a: the previous
 * step's acceleration), and the stored velocity put back before mj_step2 integrates: the
 * stride is then second order in the timestep.
 *
 * The steps to make live in the MjData's userdata: [k (next step), n (steps), dt, leg qpos
 * index, leg dof, rotor dof, leg actuator, wheel actuator, floor, L_to, d, correct velocity
 * terms (0/1)], then the n leg targets, then the n wheel torques.  qpos is (x, z, pitch,
 * rotor, l - L_to) (coordinates.Coordinates).  The steps are checked as the engine's loop
 * checks them: after every eighth step and the last, the foot below the floor or the
 * pitch outside (0, pi).
 * Build: cc -O2 -ffp-contract=off -shared -fPIC (see native.py). */
#include <float.h>
#include <math.h>
#include <mujoco/mujoco.h>

#define SLOM_MAXNV 64

enum { U_K, U_N, U_DT, U_IQ_LEG, U_IV_LEG, U_IV_ROTOR, U_A_LEG, U_A_WHEEL, U_FLOOR, U_L_TO, U_D,
       U_CORRECT, U_HEADER };

int slom_tracked_header(void) { return U_HEADER; }

/* coordinates.Coordinates.foot: the foot tip's (x, z) at q, for the leg's L_to and offset d */
static void foot(const double* q, double L_to, double dd, double* xz) {
  double l = q[4] + L_to, s = sin(q[2]), c = cos(q[2]);
  xz[0] = q[0] - l * c + dd * s;
  xz[1] = q[1] - l * s - dd * c;
}

/* flight.failed on the state q, in its own arithmetic: 1 the foot below the floor, 2 the
 * pitch outside (0, pi), else 0 */
static int flight_code(const double* q, double L_to, double dd, double y_floor) {
  double xz[2];
  foot(q, L_to, dd, xz);
  if (xz[1] < y_floor) return 1;
  if (!(0 < q[2] && q[2] < M_PI)) return 2;
  return 0;
}

/* flight_code with the userdata header's L_to, d and floor */
static int header_flight_code(const mjData* d, const mjtNum* u) {
  return flight_code(d->qpos, u[U_L_TO], u[U_D], u[U_FLOOR]);
}

/* stepper.check's test: a non-finite state, or (with warnings) a MuJoCo warning counted */
static int broken(const mjModel* m, const mjData* d, int warnings) {
  for (int i = 0; i < m->nq; i++) if (!isfinite(d->qpos[i])) return 1;
  for (int i = 0; i < m->nv; i++) if (!isfinite(d->qvel[i])) return 1;
  if (warnings) for (int i = 0; i < mjNWARNING; i++) if (d->warning[i].number) return 1;
  return 0;
}

/* One tracked step: step k of the userdata's n (k < n) */
static void tracked_step(const mjModel* m, mjData* d) {
  mjtNum* u = d->userdata;
  int k = (int)u[U_K], n = (int)u[U_N], nv = m->nv;
  int iq = (int)u[U_IQ_LEG], iv = (int)u[U_IV_LEG], ir = (int)u[U_IV_ROTOR];
  int al = (int)u[U_A_LEG], aw = (int)u[U_A_WHEEL], correct = u[U_CORRECT] != 0.0;
  mjtNum dt = u[U_DT];
  const mjtNum* targets = u + U_HEADER;
  const mjtNum* torques = targets + n;
  mjtNum rhs[2 * SLOM_MAXNV], sol[2 * SLOM_MAXNV], vs[SLOM_MAXNV];

  /* mj_step1, its velocity stage at the step's own time with the correction */
  int energy = mjENABLED(mjENBL_ENERGY);
  mj_checkPos(m, d);
  mj_checkVel(m, d);
  mj_fwdPosition(m, d);
  mj_sensorPos(m, d);
  if (energy) mj_energyPos(m, d);
  if (correct) {
    for (int i = 0; i < nv; i++) {
      vs[i] = d->qvel[i];
      d->qvel[i] = vs[i] + 0.5 * dt * d->qacc[i];
      d->qfrc_applied[i] = 0.0;
    }
  }
  mj_fwdVelocity(m, d);
  mj_sensorVel(m, d);
  if (energy) mj_energyVel(m, d);
  if (correct) for (int i = 0; i < nv; i++) d->qvel[i] = vs[i];
  /* the wheel torque; the smooth forces (no constraint is active in the tracked flight)
   * and the leg's unit vector through M^-1; the leg force */
  d->ctrl[aw] = torques[k];
  for (int i = 0; i < nv; i++) {
    rhs[i] = d->qfrc_passive[i] - d->qfrc_bias[i] + d->qfrc_applied[i];
    rhs[nv + i] = 0.0;
  }
  rhs[ir] += m->actuator_gear[6 * aw] * d->ctrl[aw];
  rhs[nv + iv] = 1.0;
  mj_solveM(m, d, sol, rhs, 2);
  mjtNum a0 = sol[iv], x = sol[nv + iv];
  d->ctrl[al] = (((targets[k] - d->qpos[iq]) / dt - d->qvel[iv]) / dt - a0) / x;
  u[U_K] = k + 1;
  mj_step2(m, d);
}

/* The userdata's n tracked steps from its step k, checked after every eighth step and the
 * last (counted from 0, as flight.tracked_code counts them).  Returns 0, or flight_code's
 * code for the floor in the userdata; *steps counts the steps made. */
static int tracked_run(const mjModel* m, mjData* d, long* steps) {
  mjtNum* u = d->userdata;
  int n = (int)u[U_N];
  if (m->nv > SLOM_MAXNV || m->nuserdata < U_HEADER + 2 * n) return -1;
  for (int k = (int)u[U_K]; k < n; k++) {
    tracked_step(m, d);
    (*steps)++;
    if (k % 8 == 7 || k == n - 1) {
      int code = header_flight_code(d, u);
      if (code) return code;
    }
  }
  return 0;
}

/* tracked_run for the engine's Python loop (flight._native): out[0], the steps made */
int slom_tracked_steps(const mjModel* m, mjData* d, double* out) {
  long steps = 0;
  int code = tracked_run(m, d, &steps);
  out[0] = (double)steps;
  return code;
}

/* Brent's root finder of f(k, .) on [a, b] (f(a), f(b) of opposite signs), to xtol + rtol |x|:
 * scipy.optimize.brentq's steps (its rtol is 4 eps, its maxiter 100), as roots.brent does */
typedef double (*scalar_fn)(const double* k, double x);

static double brent(scalar_fn f, const double* k, double a, double b, double xtol) {
  const double rtol = 4.0 * DBL_EPSILON;
  const int maxiter = 100;
  double xpre = a, xcur = b, xblk = 0.0, fblk = 0.0, spre = 0.0, scur = 0.0;
  double fpre = f(k, xpre), fcur = f(k, xcur);
  if (fpre == 0.0) return xpre;
  if (fcur == 0.0) return xcur;
  for (int i = 0; i < maxiter; i++) {
    if (fpre != 0.0 && fcur != 0.0 && ((fpre < 0.0) != (fcur < 0.0))) {
      xblk = xpre;
      fblk = fpre;
      spre = scur = xcur - xpre;
    }
    if (fabs(fblk) < fabs(fcur)) {
      xpre = xcur; xcur = xblk; xblk = xpre;
      fpre = fcur; fcur = fblk; fblk = fpre;
    }
    double delta = (xtol + rtol * fabs(xcur)) / 2.0;
    double sbis = (xblk - xcur) / 2.0;
    if (fcur == 0.0 || fabs(sbis) < delta) return xcur;
    if (fabs(spre) > delta && fabs(fcur) < fabs(fpre)) {
      double stry;
      if (xpre == xblk) {
        stry = -fcur * (xcur - xpre) / (fcur - fpre);                 /* secant */
      } else {
        double dpre = (fpre - fcur) / (xpre - xcur);                  /* inverse quadratic */
        double dblk = (fblk - fcur) / (xblk - xcur);
        stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre));
      }
      double lim = 3.0 * fabs(sbis) - delta;
      if (2.0 * fabs(stry) < (lim < fabs(spre) ? lim : fabs(spre))) {
        spre = scur;
        scur = stry;
      } else {
        spre = scur = sbis;
      }
    } else {
      spre = scur = sbis;
    }
    xpre = xcur;
    fpre = fcur;
    xcur += fabs(scur) > delta ? scur : (sbis > 0.0 ? delta : -delta);
    fcur = f(k, xcur);
  }
  return xcur;
}

/* The pinned stance (pinned.stance_loop) in C: the loop of the Python path, step by step in
 * the same operations and order, so the two give bit-identical strides.  Each step: the
 * forward dynamics, the ground's force on the foot (the leg's interaction force after
 * mj_rnePostConstraint), the peak of |R_x / R_y| and the first time it exceeds mu, then one
 * RK4 step of the stance model (mj_step less its repeated forward); until the foot lifts
 * (R_y <= 0), the leg reaches L_to from below (not for a natural take-off), the leg leaves
 * (0, pi), the stance outlasts t_max, or MuJoCo's state is non-finite or warns.  At a
 * take-off, the take-off inside the last step (pinned.takeoff): the fraction s of the step
 * where l = L_to, by Brent's method on the cubic Hermite of l, the state there from the
 * Hermites of q (with v) and v (with a), written into the data, and the ground's force
 * there counted in the friction peak.  `out` (slom_stance_out_size() numbers): what the
 * Python loop holds when it ends, in the order of the S_ names. */
enum { S_CODE, S_STEPS, S_FR, S_SLIP_T, S_RY, S_HAS_PREV, S_R_PREV, S_QB_PREV,
       S_Q0 = S_QB_PREV + 2, S_V0 = S_Q0 + 3, S_A0 = S_V0 + 3, S_T0 = S_A0 + 3, S_TO_S, S_TO_TH,
       S_TO_THD, S_TO_LD, S_TO_ROTD, S_N };
enum { STANCE_LIFTED = 1, STANCE_TAKEOFF, STANCE_FELL, STANCE_TIMEOUT, STANCE_BROKEN };

int slom_stance_out_size(void) { return S_N; }

/* pinned.hermite: the cubic Hermite on [0, h] from k = (y0, y1, m0, m1, h), at the fraction s */
static double hermite(const double* k, double s) {
  double s2 = s * s, s3 = s * s * s;
  return ((2 * s3 - 3 * s2 + 1) * k[0] + (s3 - 2 * s2 + s) * k[4] * k[2] + (-2 * s3 + 3 * s2) * k[1]
          + (s3 - s2) * k[4] * k[3]);
}

/* pinned.takeoff: the take-off inside the last step, from out's state at its start */
static void stance_takeoff(const mjModel* m, mjData* d, int b_leg, double mu, double* out) {
  double h = m->opt.timestep, q1[3], v1[3], a1[3];
  const double *q0 = out + S_Q0, *v0 = out + S_V0, *a0 = out + S_A0;
  for (int i = 0; i < 3; i++) { q1[i] = d->qpos[i]; v1[i] = d->qvel[i]; }
  mj_forward(m, d);
  for (int i = 0; i < 3; i++) a1[i] = d->qacc[i];
  double kl[5] = {q0[1], q1[1], v0[1], v1[1], h};
  double s = brent(hermite, kl, 0.0, 1.0, 1e-15);
  double kth[5] = {q0[0], q1[0], v0[0], v1[0], h};
  double th = hermite(kth, s), w[3];
  for (int i = 0; i < 3; i++) {
    double kv[5] = {v0[i], v1[i], a0[i], a1[i], h};
    w[i] = hermite(kv, s);
  }
  d->qpos[0] = th;
  d->qpos[1] = 0.0;
  for (int i = 0; i < 3; i++) d->qvel[i] = w[i];
  mj_forward(m, d);
  mj_rnePostConstraint(m, d);
  double R_x = d->cfrc_int[6 * b_leg + 3], R_y = d->cfrc_int[6 * b_leg + 5];
  if (R_y > 0) {
    double ratio = fabs(R_x) / R_y;
    if (ratio > out[S_FR]) out[S_FR] = ratio;        /* Python's max(fr, ratio) */
    if (isnan(out[S_SLIP_T]) && fabs(R_x) > mu * R_y) out[S_SLIP_T] = out[S_T0] + s * h;
  }
  out[S_TO_S] = s;
  out[S_TO_TH] = th;
  out[S_TO_THD] = w[0];
  out[S_TO_LD] = w[1];
  out[S_TO_ROTD] = w[2];
}

void slom_pinned_stance(const mjModel* m, mjData* d, int b_leg, double mu, int natural,
                        double t_td, double t_max, double* out) {
  double fr = 0.0, slip_t = NAN, R_y = 0.0;
  int code = 0;
  long steps = 0;
  out[S_HAS_PREV] = 0.0;
  if (m->nq != 3 || m->nv != 3) { out[S_CODE] = -1.0; return; }   /* not the stance model */
  for (;;) {
    mj_forward(m, d);
    mj_rnePostConstraint(m, d);
    double R_x = d->cfrc_int[6 * b_leg + 3];
    R_y = d->cfrc_int[6 * b_leg + 5];
    if (R_y <= 0.0) { code = STANCE_LIFTED; break; }
    double ratio = fabs(R_x) / R_y;
    if (ratio > fr) fr = ratio;                      /* Python's max(fr, ratio) */
    if (isnan(slip_t) && ratio > mu) slip_t = d->time;
    out[S_HAS_PREV] = 1.0;
    out[S_R_PREV] = R_y;
    out[S_QB_PREV] = d->qpos[0];
    out[S_QB_PREV + 1] = d->qpos[1];
    for (int i = 0; i < 3; i++) {
      out[S_Q0 + i] = d->qpos[i];
      out[S_V0 + i] = d->qvel[i];
      out[S_A0 + i] = d->qacc[i];
    }
    out[S_T0] = d->time;
    /* mj_step(m, d) without its first mj_forward, which would repeat the one above (the
     * stance model has no constraint and its forward dynamics depend on the state alone):
     * mj_step's checks, then its RK4 integrator.  A check that resets the data (a bad
     * position or velocity) makes mj_step's forward see the reset state: redo it then. */
    int bad = d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number;
    mj_checkPos(m, d);
    mj_checkVel(m, d);
    if (d->warning[mjWARN_BADQPOS].number + d->warning[mjWARN_BADQVEL].number != bad) mj_forward(m, d);
    mj_checkAcc(m, d);
    if (m->opt.integrator == mjINT_RK4) mj_RungeKutta(m, d, 4);
    else mj_step(m, d);       /* not the stance model's integrator: the whole step, as before */
    steps++;
    if (broken(m, d, 1)) { code = STANCE_BROKEN; break; }
    if (!natural && out[S_Q0 + 1] < 0.0 && 0.0 <= d->qpos[1]) { code = STANCE_TAKEOFF; break; }
    if (!(0.0 < d->qpos[0] && d->qpos[0] < M_PI)) { code = STANCE_FELL; break; }
    if (d->time - t_td > t_max) { code = STANCE_TIMEOUT; break; }
  }
  out[S_CODE] = code;
  out[S_STEPS] = (double)steps;
  out[S_FR] = fr;
  out[S_SLIP_T] = slip_t;
  out[S_RY] = R_y;
  if (code == STANCE_TAKEOFF) stance_takeoff(m, d, b_leg, mu, out);
}

/* The compliant stance (landing.land_and_stance after the landing impact) in C: the loop of
 * its Python path (contact_steps._stance_python), step by step in the same operations and order.
 * Each step: the state before it kept (for the take-off's interpolation), mj_step, the most
 * constraint rows, the foot contact's depth, normal and tangential force, then the checks:
 * the leg at L_to from below (or extending at the stop) is the take-off; the stance past
 * its time limit; the pitch outside (0, pi); the foot's height above its touchdown height,
 * its peak counted; the time without contact counted, in all and in the present stretch,
 * a stretch beyond the lift time being a lift; the friction ratio's peak over the steps whose
 * normal force is at least the stated share of the weight.  k: [leg qpos index, pitch qpos
 * index, L_to, d, touchdown height, touchdown time, the stance's time limit, lift time, that
 * least normal force]; out (slom_contact_sizes): in the order of the C_ names, its running
 * figures (friction peak, depth, foot height, time without contact, the present stretch and
 * the longest, constraint rows) read at the start and written at the end. */
enum { K_IQ_LEG, K_IQ_PITCH, K_L_TO, K_D, K_Z_TD, K_T_TD, K_T_MAX, K_LIFT, K_FN_MIN, K_N };
enum { C_CODE, C_STEPS, C_FR, C_PEN, C_HOP, C_AIR, C_STRETCH, C_LONGEST, C_NEFC, C_T0, C_Q0,
       C_V0 = C_Q0 + 5, C_N = C_V0 + 5 };
enum { CONTACT_TAKEOFF = 1, CONTACT_TIMEOUT, CONTACT_FELL, CONTACT_LIFTED };

int slom_contact_sizes(int* sizes) { sizes[0] = K_N; return C_N; }

/* One step of the compliant landing or stance: the state before it kept (for the take-off's
 * interpolation), mj_step, the most constraint rows, the contact's depth's peak; f: its
 * normal force, the size of its tangential force and that force along the world's x (zeros
 * without contact); the time without contact counted, in all and in the present stretch,
 * and the longest stretch.  Returns the friction ratio (0 below the least normal force). */
static double contact_step(const mjModel* m, mjData* d, const double* k, double* out, double* f) {
  double f6[6];
  for (int i = 0; i < 5; i++) { out[C_Q0 + i] = d->qpos[i]; out[C_V0 + i] = d->qvel[i]; }
  out[C_T0] = d->time;
  mj_step(m, d);
  if (d->nefc > out[C_NEFC]) out[C_NEFC] = d->nefc;
  f[0] = f[1] = f[2] = 0.0;
  if (d->ncon) {
    double depth = -d->contact[0].dist;
    depth = depth < 0.0 ? 0.0 : depth;
    if (depth > out[C_PEN]) out[C_PEN] = depth;
    mj_contactForce(m, d, 0, f6);
    f[0] = f6[0];
    f[1] = sqrt(f6[1] * f6[1] + f6[2] * f6[2]);
    f[2] = f6[1] * d->contact[0].frame[3] + f6[2] * d->contact[0].frame[6];
  }
  if (f[0] <= 0.0) {
    out[C_AIR] += m->opt.timestep;
    out[C_STRETCH] += m->opt.timestep;
    if (out[C_STRETCH] > out[C_LONGEST]) out[C_LONGEST] = out[C_STRETCH];
  } else {
    out[C_STRETCH] = 0.0;
  }
  return f[0] >= k[K_FN_MIN] ? f[1] / f[0] : 0.0;
}

/* The checks after a step, the take-off's aside: the stance past its time limit, the pitch
 * outside (0, pi), a stretch without contact beyond the lift time (the foot's height above
 * its touchdown height counted before, its peak); the code that ends the stance, or 0. */
static int contact_checks(const mjData* d, const double* k, double* out) {
  double xz[2];
  if (d->time - k[K_T_TD] > k[K_T_MAX]) return CONTACT_TIMEOUT;
  if (!(0 < d->qpos[(int)k[K_IQ_PITCH]] && d->qpos[(int)k[K_IQ_PITCH]] < M_PI)) return CONTACT_FELL;
  foot(d->qpos, k[K_L_TO], k[K_D], xz);
  double h = xz[1] - k[K_Z_TD];
  if (h > out[C_HOP]) out[C_HOP] = h;
  if (out[C_STRETCH] > k[K_LIFT]) return CONTACT_LIFTED;
  return 0;
}

void slom_contact_stance(const mjModel* m, mjData* d, const double* k, double* out) {
  int il = (int)k[K_IQ_LEG], code = 0;
  double f[3];
  long steps = 0;
  if (m->nq != 5 || m->nv != 5) { out[C_CODE] = -1.0; return; }   /* not the flight model */
  for (;;) {
    double ratio = contact_step(m, d, k, out, f);
    steps++;
    if (d->qpos[il] >= 0.0 && (out[C_Q0 + il] < 0.0 || d->qvel[il] > 0)) { code = CONTACT_TAKEOFF; break; }
    if ((code = contact_checks(d, k, out))) break;
    if (ratio > out[C_FR]) out[C_FR] = ratio;
  }
  out[C_CODE] = code;
  out[C_STEPS] = (double)steps;
}

/* The touchdown prediction of the flight (touchdown.predict_touchdown), in the same
 * operations and order as its Python path, so the two give the same bits: the acceleration
 * with the leg held (Stepper.held_accel, left in qacc as that leaves it), the state at the
 * step's own time, and the first time the rigid hopper's foot reaches the height, with its
 * system CG ballistic and its pitch rate constant: bracketed on the grid of t_max / (n - 1)
 * steps from t = 0, then located by Brent's method.  Returns 0 when the foot is at or below
 * the height now, INFINITY when it never gets there within t_max.  qpos and qvel are
 * (x, z, pitch, rotor, l - L_to) (coordinates.Coordinates).  `c`: the T_ numbers. */
enum { T_DT, T_IV_LEG, T_A_LEG, T_L_TO, T_D, T_H, T_M_B, T_M_L, T_M, T_G, T_HEIGHT, T_T_MAX,
       T_GRID, T_N };

int slom_touchdown_size(void) { return T_N; }

/* the foot's height above the landing height at time t, from k = (yc, vyc, g, rx, rz, w, H) */
static double td_height(const double* k, double t) {
  double s = sin(k[5] * t), c = cos(k[5] * t);
  return k[0] + k[1] * t - 0.5 * k[2] * t * t + s * k[3] + c * k[4] - k[6];
}

/* Stepper.held_accel: qacc with the leg actuator holding the leg (zero leg acceleration),
 * left in qacc as that leaves it */
static void held_accel(const mjModel* m, mjData* d, const double* c) {
  int nv = m->nv, iv = (int)c[T_IV_LEG];
  double e[SLOM_MAXNV], x[SLOM_MAXNV];
  d->ctrl[(int)c[T_A_LEG]] = 0.0;
  for (int i = 0; i < nv; i++) { d->qfrc_applied[i] = 0.0; e[i] = 0.0; }
  mj_forward(m, d);
  e[iv] = 1.0;
  mj_solveM(m, d, x, e, 1);
  double F = -d->qacc[iv] / x[iv];
  for (int i = 0; i < nv; i++) d->qacc[i] = d->qacc[i] + F * x[i];
}

double slom_predict_touchdown(const mjModel* m, mjData* d, const double* c) {
  int nv = m->nv, iv = (int)c[T_IV_LEG], n = (int)c[T_GRID];
  if (nv > SLOM_MAXNV || m->nq < 5) return NAN;
  double v[SLOM_MAXNV];
  held_accel(m, d, c);
  double half = 0.5 * c[T_DT];
  for (int i = 0; i < nv; i++) v[i] = d->qvel[i] + half * d->qacc[i];
  /* the rigid hopper's (q, q') (coordinates.Coordinates.from_mujoco), its CG and foot (lagrangian) */
  double xb = d->qpos[0], yb = d->qpos[1], l = d->qpos[4] + c[T_L_TO], th = d->qpos[2];
  double ybd = v[1], ld = v[iv], thd = v[2];
  double dd = c[T_D], h = c[T_H], mb = c[T_M_B], ml = c[T_M_L], M = c[T_M];
  double s = sin(th), co = cos(th);
  double xl = xb - (l - h) * co + dd * s, yl = yb - (l - h) * s - dd * co;
  double xc = (mb * xb + ml * xl) / M, yc = (mb * yb + ml * yl) / M;
  double B = (l - h) * co - dd * s;
  double vyc = (mb * ybd + ml * (ybd - ld * s - B * thd)) / M;
  double fx = xb - l * co + dd * s, fz = yb - l * s - dd * co;
  double k[7] = {yc, vyc, c[T_G], fx - xc, fz - yc, thd, c[T_HEIGHT]};
  if (td_height(k, 0.0) <= 0.0) return 0.0;
  double step = c[T_T_MAX] / (n - 1), t_prev = 0.0;
  for (int i = 1; i < n; i++) {
    double t = i < n - 1 ? i * step : c[T_T_MAX];
    if (td_height(k, t) <= 0.0) return brent(td_height, k, t_prev, t, 1e-12);
    t_prev = t;
  }
  return INFINITY;
}

/* the userdata armed for n tracked steps of length dt holding the leg at s_target */
static void arm(mjtNum* u, int n, double dt, double s_target) {
  u[U_K] = 0.0;
  u[U_N] = n;
  u[U_DT] = dt;
  for (int i = 0; i < n; i++) {
    u[U_HEADER + i] = s_target;
    u[U_HEADER + n + i] = 0.0;
  }
}

/* Flight phase 3 of the pinned mode (flight.phase3) in C, in the same operations and order
 * as its Python path, so the two give the same bits: the leg held at s_target by the tracked
 * steps above, stepped to a few steps before the predicted touchdown (in blocks of the
 * userdata's capacity, checked as flight.tracked_code checks them), then single steps until
 * the touchdown is at most one step away, then up to three short steps onto it
 * (flight._short_step: the stored velocity moved to the short step's half, the timestep h,
 * and back).  The userdata header must be filled as flight._header fills it.  `c`: the
 * touchdown's T_ numbers; t3: the time phase 3 began.  Returns 0 at the
 * touchdown (`out`: the steps taken, then the true velocity there, v + dt/2 a), 1 for no
 * landing (none predicted, or FLIGHT_T_MAX flown), 2 when the hopper tumbled (its pitch left
 * (0, pi)), -1 for a model of other sizes. */
int slom_phase3(mjModel* m, mjData* d, const double* c, double s_target, double t3, double* out) {
  int nv = m->nv;
  if (nv > SLOM_MAXNV || m->nq < 5 || m->nuserdata < U_HEADER + 2 * 8) return -1;
  mjtNum* u = d->userdata;
  double dt = c[T_DT];
  long steps = 0;
  int code = 0;
  double t_pred = slom_predict_touchdown(m, d, c);
  if (isnan(t_pred)) return -1;
  if (!isfinite(t_pred)) { code = 1; goto end; }
  long n = (long)(t_pred / dt) - 2;
  if (n < 0) n = 0;
  int cap = (m->nuserdata - U_HEADER) / 2 / 8 * 8;
  for (long k0 = 0; k0 < n; k0 += cap) {
    int blk = (int)(n - k0 < cap ? n - k0 : cap);
    arm(u, blk, dt, s_target);
    if (tracked_run(m, d, &steps)) { code = 2; goto end; }
  }
  for (;;) {
    if (d->time - t3 > c[T_T_MAX]) { code = 1; goto end; }
    t_pred = slom_predict_touchdown(m, d, c);
    if (!isfinite(t_pred)) { code = 1; goto end; }
    if (t_pred <= dt * (1 + 1e-9)) break;
    arm(u, 1, dt, s_target);
    if (tracked_run(m, d, &steps)) { code = 2; goto end; }
  }
  for (int i = 0; i < 3; i++) {
    if (t_pred > 1e-12 * dt) {
      double h = t_pred;
      held_accel(m, d, c);
      for (int j = 0; j < nv; j++) d->qvel[j] = d->qvel[j] + 0.5 * (dt - h) * d->qacc[j];
      m->opt.timestep = h;
      arm(u, 1, h, s_target);
      tracked_step(m, d);
      m->opt.timestep = dt;
      steps++;
      held_accel(m, d, c);
      for (int j = 0; j < nv; j++) d->qvel[j] = d->qvel[j] + 0.5 * (h - dt) * d->qacc[j];
    }
    if (header_flight_code(d, u)) { code = 2; goto end; }
    t_pred = slom_predict_touchdown(m, d, c);
    if (!(isfinite(t_pred) && t_pred > 1e-12 * dt)) break;
  }
  held_accel(m, d, c);
  for (int j = 0; j < nv; j++) out[1 + j] = d->qvel[j] + 0.5 * dt * d->qacc[j];
end:
  out[0] = (double)steps;
  return code;
}

/* ---- The whole pinned stride in C (rigid_stride.RigidStride's native path) -----------
 * From the take-off state written in d (qpos, and the true velocity before the stop's
 * impact in qvel) to the end of the stance, in the same operations and order as the
 * Python path (rigid_stride._stride_python), so the two give the same bits: the rigid take-off
 * impact, flight phases 1 and 2 (the phase-2 schedule computed here, as schedule.quintic
 * and schedule.torque_shape_integral compute it), the check after phase 2, the landing
 * ground, phase 3 (slom_phase3), the rigid landing impact and the pinned stance
 * (slom_pinned_stance); the peak rotor speed and the energies on the way.  qpos and qvel are (x, z, pitch, rotor, l - L_to), the joints'
 * order coordinates.Coordinates requires.  `tc`: the touchdown's T_ numbers (its height the
 * landing ground's); `pc`: the P_ numbers; `out`: the R_ numbers (the stance's S_ numbers
 * from R_S on).  Returns out's R_CODE, or -1 for a model of other sizes. */
enum { P_A_WHEEL, P_S_FOOT, P_B_LEG, P_MU, P_NATURAL, P_STANCE_T_MAX, P_Y_GROUND, P_DS, P_TAU,
       P_PROFILE, P_PHASE1_FRACTION, P_T_A, P_T_A_MAX_FRACTION, P_K_S, P_L_0, P_I_B, P_I_L, P_I_R,
       P_G_TERRAIN, P_R_FOOT, P_TERRAIN_HALF, P_TILE, P_CHECK_WARNINGS, P_W_R0, P_N };
enum { R_CODE, R_STEPS, R_FOOT_VY, R_VY_B0, R_T_EST, R_T1, R_T2, R_E_TAKEOFF_BEFORE, R_E_TAKEOFF_AFTER,
       R_FOOT_H, R_T_TD, R_Q_TD, R_V_TD = R_Q_TD + 5, R_V_PLUS = R_V_TD + 5, R_P = R_V_PLUS + 5,
       R_E_LANDING_BEFORE = R_P + 2, R_E_LANDING_AFTER, R_X_F, R_Z_F, R_STOP_RX, R_STOP_RY, R_W_R_PEAK, R_S,
       R_N = R_S + S_N };
/* R_CODE: how the stride ended (rigid_stride.ENDS names them) */
enum { E_STANCE, E_TAKEOFF_INTO_GROUND, E_NO_FLIGHT, E_NO_PROGRESS, E_FOOT_HIT_1, E_FELL_1, E_FOOT_HIT_2,
       E_FELL_2, E_BROKEN_FLIGHT, E_STEP_TOO_HIGH, E_NO_LANDING, E_FELL_3, E_LANDING_BOUNCE, E_AT_STOP };
enum { PROFILE_STEP, PROFILE_QUADRATIC, PROFILE_SQUARE, PROFILE_TRIANGLE };

int slom_stride_sizes(int* sizes) {
  sizes[0] = P_N;
  sizes[1] = R_N;
  return R_S;
}

/* coordinates.Coordinates.energy: the total mechanical energy plus the rotor's spin, as written
 * there (lagrangian.energy's terms, in the same order) */
static double energy(const double* tc, const double* pc, const double* q, const double* v) {
  double L_to = tc[T_L_TO], dd = tc[T_D], h = tc[T_H], ml = tc[T_M_L], M = tc[T_M], g = tc[T_G];
  double z = q[1], th = q[2], l = q[4] + L_to;
  double vx = v[0], vz = v[1], vth = v[2], vl = v[4], w_r = v[2] + v[3];
  double s = sin(th), c = cos(th), lh = l - h;
  double A = lh * s + dd * c, B = lh * c - dd * s;
  double I = pc[P_I_B] + pc[P_I_L] + ml * (lh * lh + dd * dd);
  double qMq = M * vx * vx + M * vz * vz + ml * vl * vl + I * vth * vth
               + 2.0 * (-ml * c * vx * vl + ml * A * vx * vth - ml * s * vz * vl - ml * B * vz * vth
                        - dd * ml * vl * vth);
  double stretch = l - pc[P_L_0];
  double V = 0.5 * pc[P_K_S] * stretch * stretch + M * g * z - ml * g * A;
  return 0.5 * qMq + V + 0.5 * pc[P_I_R] * w_r * w_r;
}

/* impacts.Impacts.foot_jacobian: the foot tip's (x, z) Jacobian rows at d's qpos */
static void foot_jacobian(const mjModel* m, mjData* d, int site, double* J) {
  double J3[3 * SLOM_MAXNV];
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mj_jacSite(m, d, J3, NULL, site);
  for (int i = 0; i < m->nv; i++) { J[i] = J3[i]; J[m->nv + i] = J3[2 * m->nv + i]; }
}

/* impacts.Impacts.rigid: the rigid inelastic impact that brings J v to zero (k = 1 or 2
 * rows), from MuJoCo's mass matrix at qpos (the hopper free: nothing on, no force applied):
 * X = M^-1 J^T by mj_solveM, P = -(J X)^-1 J v (Cramer's rule for two rows), v+ = v + X P */
static void rigid(const mjModel* m, mjData* d, const double* qpos, const double* v, const double* J, int k,
                  double* vplus, double* P) {
  int nv = m->nv;
  double X[2 * SLOM_MAXNV], A[4], b[2];
  for (int i = 0; i < m->nu; i++) d->ctrl[i] = 0.0;
  for (int i = 0; i < nv; i++) { d->qfrc_applied[i] = 0.0; d->qpos[i] = qpos[i]; d->qvel[i] = v[i]; }
  mj_forward(m, d);
  mj_solveM(m, d, X, J, k);
  for (int i = 0; i < k; i++) {
    for (int j = 0; j < k; j++) {
      double acc = 0.0;
      for (int t = 0; t < nv; t++) acc += J[i * nv + t] * X[j * nv + t];
      A[i * 2 + j] = acc;
    }
    double acc = 0.0;
    for (int t = 0; t < nv; t++) acc += J[i * nv + t] * v[t];
    b[i] = acc;
  }
  if (k == 1) {
    P[0] = -(b[0] / A[0]);
  } else {
    double det = A[0] * A[3] - A[1] * A[2];
    P[0] = -((b[0] * A[3] - A[1] * b[1]) / det);
    P[1] = -((A[0] * b[1] - b[0] * A[2]) / det);
  }
  for (int t = 0; t < nv; t++) {
    double acc = 0.0;
    for (int i = 0; i < k; i++) acc += X[i * nv + t] * P[i];
    vplus[t] = v[t] + acc;
  }
}

/* flight._header: the tracked steps' userdata header, for no steps yet */
static void header(mjtNum* u, const double* tc, const double* pc, double y_floor, int correct) {
  u[U_K] = 0.0;
  u[U_N] = 0.0;
  u[U_DT] = tc[T_DT];
  u[U_IQ_LEG] = 4;
  u[U_IV_LEG] = tc[T_IV_LEG];
  u[U_IV_ROTOR] = 3;
  u[U_A_LEG] = tc[T_A_LEG];
  u[U_A_WHEEL] = pc[P_A_WHEEL];
  u[U_FLOOR] = y_floor;
  u[U_L_TO] = tc[T_L_TO];
  u[U_D] = tc[T_D];
  u[U_CORRECT] = correct ? 1.0 : 0.0;
}

/* schedule.torque_shape_integral of one number (its clip included) */
static double shape_integral(int profile, double s) {
  double x = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
  switch (profile) {
    case PROFILE_QUADRATIC: return 2.0 * x * x - 4.0 * (x * x * x) / 3.0;
    case PROFILE_SQUARE: return x < 0.5 ? x : 1.0 - x;
    case PROFILE_TRIANGLE:
      return x < 0.25 ? 2.0 * x * x : (x < 0.75 ? 2.0 * x - 2.0 * x * x - 0.25 : 2.0 * x * x - 4.0 * x + 2.0);
    default: return x;
  }
}

/* schedule.rotor_speed_peak: the largest |w_r| over phase 2 from I_r w_r' = -tau (4.2), at
 * 101 samples k T2 / 100 (as the compiled reference engine's phases.py computes it too) */
static double rotor_speed_peak(const double* pc, double T2) {
  double w_r0 = pc[P_W_R0], tau = pc[P_TAU];
  if (tau == 0.0) return fabs(w_r0);
  double peak = 0.0;
  for (int k = 0; k <= 100; k++) {
    double t = (double)k * T2 / 100.0;
    double w = fabs(w_r0 - tau * T2 * shape_integral((int)pc[P_PROFILE], t / T2) / pc[P_I_R]);
    if (k == 0 || w > peak) peak = w;
  }
  return peak;
}

/* flight.tracked_code: n tracked steps, phase 1 (the leg at the stop, no torque) or phase 2
 * (the quintic from t2 over T2 and the torque's window averages, at the step times t0 +
 * dt k), in blocks of the userdata's capacity, checked every eighth step and at the last.
 * Returns 0, or flight_code's code. */
static int tracked(mjModel* m, mjData* d, const double* tc, const double* pc, long n, int phase2,
                   double t0, double t2, double T2, double y_floor, long* steps, int correct) {
  mjtNum* u = d->userdata;
  double dt = tc[T_DT], L_to = tc[T_L_TO], ds = pc[P_DS], tau = pc[P_TAU];
  int profile = (int)pc[P_PROFILE];
  int cap = (m->nuserdata - U_HEADER) / 2 / 8 * 8;
  header(u, tc, pc, y_floor, correct);
  for (long k0 = 0; k0 < n; k0 += cap) {
    int blk = (int)(n - k0 < cap ? n - k0 : cap);
    u[U_K] = 0.0;
    u[U_N] = blk;
    for (int j = 0; j < blk; j++) {
      double target = 0.0, torque = 0.0;
      if (phase2) {
        double t = t0 + dt * (double)(k0 + j);
        double s = (t + dt - t2) / T2;
        s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
        double s2 = s * s;
        target = (L_to - ds * s2 * s * (10 - 15 * s + 6 * s2)) - L_to;
        if (tau != 0.0)
          torque = tau * (shape_integral(profile, (t + 0.5 * dt - t2) / T2)
                          - shape_integral(profile, (t - 0.5 * dt - t2) / T2)) * T2 / dt;
      }
      u[U_HEADER + j] = target;
      u[U_HEADER + blk + j] = torque;
    }
    /* blocks of whole eights: each block's checks fall where the whole run's do */
    int code = tracked_run(m, d, steps);
    if (code) return code;
  }
  return 0;
}

/* rigid_stride._land_python: flight phase 3 (slom_phase3 from the leg at s_target,
 * phase 3 begun at t3): the rigid landing impact and the stance */
int slom_pinned_land(mjModel* m, mjData* d, const mjModel* mB, mjData* dB, const double* tc,
                     const double* pc, double s_target, double t3, double* out) {
  int nv = m->nv;
  if (nv != 5 || m->nq != 5 || mB->nq != 3 || mB->nv != 3) return -1;
  double o3[1 + SLOM_MAXNV], J[2 * SLOM_MAXNV];
  long steps = (long)out[R_STEPS];
  header(d->userdata, tc, pc, -1e300, 1);
  int code = slom_phase3(m, d, tc, s_target, t3, o3);
  steps += (long)o3[0];
  out[R_STEPS] = (double)steps;
  if (code < 0) return out[R_CODE] = -1;
  if (code == 1) return out[R_CODE] = E_NO_LANDING;
  if (code == 2) return out[R_CODE] = E_FELL_3;
  double *q = out + R_Q_TD, *v = out + R_V_TD, *vp = out + R_V_PLUS, *P = out + R_P;
  for (int i = 0; i < nv; i++) { q[i] = d->qpos[i]; v[i] = o3[1 + i]; }
  out[R_T_TD] = d->time;
  out[R_E_LANDING_BEFORE] = energy(tc, pc, q, v);
  foot_jacobian(m, d, (int)pc[P_S_FOOT], J);
  rigid(m, d, q, v, J, 2, vp, P);
  out[R_E_LANDING_AFTER] = energy(tc, pc, q, vp);
  double xz[2];
  foot(q, tc[T_L_TO], tc[T_D], xz);
  out[R_X_F] = xz[0];
  out[R_Z_F] = xz[1];
  if (P[1] <= 0) return out[R_CODE] = E_LANDING_BOUNCE;
  /* the stance model's state: (theta, l - L_to, rotor angle), rates (theta', l', rotor's) */
  double L_to = tc[T_L_TO], t_td = d->time;
  mj_resetData(mB, dB);
  dB->qpos[0] = q[2];
  dB->qpos[1] = (q[4] + L_to) - L_to;
  dB->qpos[2] = q[3];
  dB->qvel[0] = vp[2];
  dB->qvel[1] = vp[4];
  dB->qvel[2] = (vp[2] + vp[3]) - vp[2];
  dB->time = t_td;
  int b_leg = (int)pc[P_B_LEG], natural = (int)pc[P_NATURAL];
  if (!natural && dB->qpos[1] >= 0.0 && dB->qvel[1] > 0.0) {
    mj_forward(mB, dB);
    mj_rnePostConstraint(mB, dB);
    out[R_STOP_RX] = dB->cfrc_int[6 * b_leg + 3];
    out[R_STOP_RY] = dB->cfrc_int[6 * b_leg + 5];
    return out[R_CODE] = E_AT_STOP;
  }
  slom_pinned_stance(mB, dB, b_leg, pc[P_MU], natural, t_td, pc[P_STANCE_T_MAX], out + R_S);
  out[R_STEPS] = (double)(steps + (long)out[R_S + S_STEPS]);
  if (out[R_S + S_CODE] < 0) return out[R_CODE] = -1;
  return out[R_CODE] = E_STANCE;
}

int slom_pinned_stride(mjModel* m, mjData* d, const mjModel* mB, mjData* dB, const double* tc,
                       const double* pc, double* out) {
  int nv = m->nv;
  if (nv != 5 || m->nq != 5 || mB->nq != 3 || mB->nv != 3) return out[R_CODE] = -1;
  double q[SLOM_MAXNV], v[SLOM_MAXNV], vp[SLOM_MAXNV], P[2], J[2 * SLOM_MAXNV], x[SLOM_MAXNV];
  double dt = tc[T_DT];
  long steps = 0;
  out[R_STEPS] = 0.0;
  for (int i = 0; i < nv; i++) { q[i] = d->qpos[i]; v[i] = d->qvel[i]; }
  out[R_E_TAKEOFF_BEFORE] = energy(tc, pc, q, v);
  /* the rigid take-off impact: the stop's row (l' -> 0) */
  double row[SLOM_MAXNV];
  for (int i = 0; i < nv; i++) row[i] = 0.0;
  row[4] = 1.0;
  rigid(m, d, q, v, row, 1, vp, P);
  foot_jacobian(m, d, (int)pc[P_S_FOOT], J);
  double foot_vy = 0.0;
  for (int i = 0; i < nv; i++) foot_vy += J[nv + i] * vp[i];
  out[R_FOOT_VY] = foot_vy;
  if (foot_vy < -1e-12) return out[R_CODE] = E_TAKEOFF_INTO_GROUND;
  for (int i = 0; i < nv; i++) d->qvel[i] = vp[i];
  held_accel(m, d, tc);
  for (int i = 0; i < nv; i++) { d->qpos[i] = q[i]; d->qvel[i] = vp[i] - 0.5 * dt * d->qacc[i]; }
  d->time = 0.0;
  double vy = vp[1];
  out[R_VY_B0] = vy;
  if (vy <= 0) return out[R_CODE] = E_NO_FLIGHT;
  /* schedule.flight_times and long_flight */
  double T_est = 2.0 * vy / tc[T_G];
  double T1 = pc[P_PHASE1_FRACTION] * T_est, T2 = pc[P_T_A_MAX_FRACTION] * T_est;
  if (pc[P_T_A] <= T2) T2 = pc[P_T_A];
  out[R_T_EST] = T_est;
  out[R_T1] = T1;
  out[R_T2] = T2;
  if (!(T_est <= tc[T_T_MAX])) return out[R_CODE] = E_NO_PROGRESS;
  double t2 = T1, t3 = T1 + T2, y_floor = pc[P_Y_GROUND] - 1e-6;
  double n1 = ceil((t2 - 0.5 * dt - d->time) / dt - 1e-9);
  int code = tracked(m, d, tc, pc, n1 > 0 ? (long)n1 : 0, 0, 0.0, 0.0, 1.0, y_floor, &steps, 1);
  out[R_STEPS] = (double)steps;
  if (code) return out[R_CODE] = code == 1 ? E_FOOT_HIT_1 : E_FELL_1;
  held_accel(m, d, tc);
  for (int i = 0; i < nv; i++) { q[i] = d->qpos[i]; x[i] = d->qvel[i] + 0.5 * dt * d->qacc[i]; }
  out[R_E_TAKEOFF_AFTER] = energy(tc, pc, q, x);
  double n2 = ceil((t3 - d->time) / dt + 0.5 - 1e-9);
  code = tracked(m, d, tc, pc, n2 > 0 ? (long)n2 : 0, 1, d->time, t2, T2, y_floor, &steps, 1);
  out[R_STEPS] = (double)steps;
  if (code) return out[R_CODE] = code == 1 ? E_FOOT_HIT_2 : E_FELL_2;
  out[R_W_R_PEAK] = rotor_speed_peak(pc, T2);
  d->ctrl[(int)pc[P_A_WHEEL]] = 0.0;
  if (broken(m, d, (int)pc[P_CHECK_WARNINGS])) return out[R_CODE] = E_BROKEN_FLIGHT;
  double xz[2], H = tc[T_HEIGHT];
  foot(d->qpos, tc[T_L_TO], tc[T_D], xz);
  out[R_FOOT_H] = xz[1] - H;
  if (out[R_FOOT_H] <= 0) return out[R_CODE] = E_STEP_TOO_HIGH;
  /* world.set_ground(H, foot x): the terrain's top face at H, centred on the tile grid */
  mjtNum* pos = m->geom_pos + 3 * (int)pc[P_G_TERRAIN];
  pos[0] = pc[P_TILE] * nearbyint(xz[0] / pc[P_TILE]);
  pos[2] = H - pc[P_R_FOOT] - pc[P_TERRAIN_HALF];
  return slom_pinned_land(m, d, mB, dB, tc, pc, -pc[P_DS], t3, out);
}

/* The compliant landing and stance (landing._impact_and_stance from the touchdown, without
 * a natural take-off) in one call: the landing impact's steps in the same operations and
 * order as its Python loop, then the stance's (slom_contact_stance).  Each impact step:
 * the state before it kept, mj_step, the most constraint rows, the contact's depth and
 * force counted as a stance step counts them; the force (normal, tangential along x) of the
 * first KL_NF steps kept; the state after step KL_N_IMPACT kept (the landing's energy is
 * read there); the foot's vertical speed (its Jacobian at the step's end, the velocity half
 * a step on), the first step where it is at most 1 % of the touchdown's being the impact's
 * end; then the stance's checks, a leg extending at the stop a take-off only from step
 * KL_N_IMPACT on, and the friction peak counted only after that step.  The impact is over
 * after KL_NF steps once its end is found.  k: the stance's K_ numbers, then the KL_ ones
 * (the touchdown's vertical speed, the timestep, the foot tip's site, the impact's steps,
 * the steps whose forces are kept, the impact's end found before: 0); out: the stance's C_
 * numbers (C_STEPS counts both stretches), then the L_ ones. */
#define LAND_NF_MAX 8
enum { KL_VZ_TD = K_N, KL_DT, KL_SITE, KL_N_IMPACT, KL_NF, KL_IMPACT0, KL_N };
enum { L_IMPACT_N = C_N, L_IMPACT_END, L_NF, L_F, L_Q3 = L_F + 2 * LAND_NF_MAX, L_V3 = L_Q3 + 5,
       L_A3 = L_V3 + 5, L_SIZE = L_A3 + 5 };

int slom_land_sizes(int* sizes) { sizes[0] = KL_N; return L_SIZE; }

void slom_contact_land(const mjModel* m, mjData* d, const double* k, double* out) {
  int il = (int)k[K_IQ_LEG], code = 0, n_imp = (int)k[KL_N_IMPACT], nf = (int)k[KL_NF];
  int site = (int)k[KL_SITE], impact = (int)k[KL_IMPACT0], n = 0, nv = m->nv, done = 0;
  double f[3], J[2 * SLOM_MAXNV], v[SLOM_MAXNV], hdt = 0.5 * k[KL_DT], vz_end = 0.01 * k[KL_VZ_TD];
  if (m->nq != 5 || m->nv != 5 || nf > LAND_NF_MAX || nf < 1) { out[C_CODE] = -1.0; return; }
  while (!done) {
    double ratio = contact_step(m, d, k, out, f);
    n++;
    if (n <= nf) { out[L_F + 2 * (n - 1)] = f[0]; out[L_F + 2 * (n - 1) + 1] = f[2]; }
    if (n == n_imp)
      for (int i = 0; i < 5; i++) { out[L_Q3 + i] = d->qpos[i]; out[L_V3 + i] = d->qvel[i]; out[L_A3 + i] = d->qacc[i]; }
    for (int i = 0; i < nv; i++) v[i] = d->qvel[i] + hdt * d->qacc[i];
    foot_jacobian(m, d, site, J);
    double vz = 0.0;
    for (int i = 0; i < nv; i++) vz += J[nv + i] * v[i];
    if (fabs(vz) <= vz_end && impact == 0) impact = n;
    done = n >= nf && impact > 0;
    if (d->qpos[il] >= 0.0 && (out[C_Q0 + il] < 0.0 || (n >= n_imp && d->qvel[il] > 0))) { code = CONTACT_TAKEOFF; break; }
    if ((code = contact_checks(d, k, out))) break;
    if (n > n_imp && ratio > out[C_FR]) out[C_FR] = ratio;
  }
  out[L_IMPACT_N] = n;
  out[L_IMPACT_END] = impact;
  out[L_NF] = n < nf ? n : nf;
  if (code == 0) {     /* the impact is over: the stance's steps */
    slom_contact_stance(m, d, k, out);
    out[C_STEPS] += (double)n;
  } else {
    out[C_CODE] = code;
    out[C_STEPS] = (double)n;
  }
}

/* ---- The whole compliant stride in C (contact_stride.ContactStride's native path) ------
 * From the take-off state written in d (qpos, and the true velocity before the take-off
 * impact in qvel, at time 0) to the end of the stance, in the same operations and order as
 * the Python path (contact_stride._stride_python, then landing.land_and_stance), so the
 * two give the same bits: the take-off impact the stop performs (impacts.Impacts.start:
 * its two passes), the take-off's steps (X_TAKEOFF_STEPS with the stop, then two with the
 * leg force that puts the leg on the stop), flight phase 1 latched at the stop
 * beside the stop and the contact (world.World.hold_at_stop), the check after it, phase 2
 * tracked with the contact off, the check after phase 2 and the landing ground, phase 3
 * latched at L_to - Delta s to the step whose end crosses the landing height, the
 * touchdown read inside that step, the stance's own timestep switched in (where it has
 * one), the landing impact the contact performs (impacts.Impacts.start again) and the
 * landing and stance (slom_contact_land).  The world's switches (contact, stop, latch)
 * set the model's disableflags and integrator from the table Python's world.World makes
 * (its X_ numbers), as World._apply sets them.  `tc`: the touchdown's T_ numbers (its
 * height the landing ground's, its timestep the flight's); `pc`: the pinned stride's P_
 * numbers; `x`: the X_ numbers, the landing's K_ and KL_ numbers at X_LAND (the touchdown's
 * height, time and vertical speed and the stance's timestep filled in here); `out`: the Q_
 * numbers, the landing's C_ and L_ numbers from Q_L on.  Returns out's Q_CODE, or -1 for a
 * model of other sizes. */
enum { X_FLAGS, X_INTEGRATOR = X_FLAGS + 8, X_E_LATCH = X_INTEGRATOR + 8, X_G_FOOT, X_STANCE_DT,
       X_TAKEOFF_STEPS, X_LAND, X_N = X_LAND + KL_N };
enum { Q_CODE, Q_STEPS, Q_NEFC_TAKEOFF, Q_NEFC_FLIGHT3, Q_CONTACT, Q_LIMIT, Q_CLOCK, Q_VY_B0,
       Q_E_TAKEOFF_BEFORE, Q_E_TAKEOFF_AFTER, Q_W_R_PEAK, Q_FOOT_H, Q_T_FLIGHT3, Q_E_LANDING_BEFORE,
       Q_T_EVENT, Q_Q_TD, Q_V_TD = Q_Q_TD + 5, Q_X_TD = Q_V_TD + 5, Q_Z_TD, Q_VZ_TD, Q_T_TD, Q_L,
       Q_N = Q_L + L_SIZE };
/* Q_CODE: how the stride ended (contact_stride.ENDS names them) */
enum { Q_LANDED, Q_BROKEN, Q_NO_FLIGHT, Q_NO_PROGRESS, Q_FOOT_HIT_1, Q_FELL_1, Q_FOOT_HIT_2, Q_FELL_2,
       Q_STEP_TOO_HIGH, Q_NO_LANDING, Q_FELL_3 };

int slom_contact_stride_sizes(int* sizes) { sizes[0] = X_N; return Q_N; }

/* world.World._apply: the model's switches for (contact, stop) now and the latch's state */
static void world_apply(mjModel* m, const mjData* d, const double* x, double* out) {
  int i = 4 * (out[Q_CONTACT] != 0.0) + 2 * (out[Q_LIMIT] != 0.0) + (d->eq_active[(int)x[X_E_LATCH]] ? 1 : 0);
  m->opt.disableflags = (int)x[X_FLAGS + i];
  m->opt.integrator = (int)x[X_INTEGRATOR + i];
}

/* world.World.flags */
static void world_flags(mjModel* m, const mjData* d, const double* x, double* out, int contact, int limit) {
  out[Q_CONTACT] = contact;
  out[Q_LIMIT] = limit;
  world_apply(m, d, x, out);
}

/* world.World.latch: engaged at s_target with the leg actuator off, or released (released) */
static void world_latch(mjModel* m, mjData* d, const double* x, const double* tc, double* out, int released,
                        double s_target) {
  int e = (int)x[X_E_LATCH];
  if (released) {
    d->eq_active[e] = 0;
  } else {
    m->eq_data[mjNEQDATA * e] = s_target;
    d->eq_active[e] = 1;
    d->ctrl[(int)tc[T_A_LEG]] = 0.0;
  }
  world_apply(m, d, x, out);
}

/* impacts.Impacts.start: the pre-impact state (q, v-) at time t written for the impact the
 * constraint performs in the next steps, from a first pass over `steps` of them */
static void impact_start(mjModel* m, mjData* d, const double* x, const double* tc, double* out,
                         const double* qpos, const double* v_pre, double t, int contact, int limit, int steps,
                         int zero_leg, double dt) {
  int nv = m->nv, il = (int)tc[T_IV_LEG];
  double v_est[SLOM_MAXNV], a_plus[SLOM_MAXNV], v_s[SLOM_MAXNV];
  for (int i = 0; i < nv; i++) v_est[i] = v_pre[i];
  if (zero_leg) v_est[il] = 0.0;
  world_latch(m, d, x, tc, out, 1, 0.0);
  for (int first = 1; first >= 0; first--) {
    world_flags(m, d, x, out, 0, 0);
    for (int i = 0; i < m->nu; i++) d->ctrl[i] = 0.0;
    for (int i = 0; i < nv; i++) { d->qpos[i] = qpos[i]; d->qvel[i] = v_est[i]; }
    mj_forward(m, d);
    for (int i = 0; i < nv; i++) a_plus[i] = d->qacc[i];
    for (int i = 0; i < nv; i++) v_s[i] = v_pre[i] - 0.5 * dt * a_plus[i];
    for (int i = 0; i < nv; i++) d->qvel[i] = v_s[i];
    mj_forward(m, d);
    for (int i = 0; i < nv; i++) v_s[i] = v_s[i] - dt * (d->qacc[i] - a_plus[i]);
    for (int i = 0; i < nv; i++) { d->qpos[i] = qpos[i]; d->qvel[i] = v_s[i]; }
    d->time = t;
    world_flags(m, d, x, out, contact, limit);
    if (first) {
      for (int s = 0; s < steps; s++) mj_step(m, d);
      for (int i = 0; i < nv; i++) v_est[i] = d->qvel[i] + 0.5 * dt * d->qacc[i];
      if (zero_leg) v_est[il] = 0.0;
    }
  }
}

/* log.StrideLog.step: one step, counted, its constraint rows' most kept in *nefc */
static void log_step(const mjModel* m, mjData* d, long* steps, double* nefc) {
  mj_step(m, d);
  (*steps)++;
  if (d->nefc > *nefc) *nefc = d->nefc;
}

/* landing.stance_clock: the landing's and the stance's own timestep dt (the contact's time
 * constant the same number of those steps, on the foot and the terrain); returns the
 * timestep it replaced */
static double stance_clock(mjModel* m, const double* x, const double* pc, double dt) {
  int g_foot = (int)x[X_G_FOOT], g_terrain = (int)pc[P_G_TERRAIN];
  double old = m->opt.timestep;
  double steps = m->geom_solref[mjNREF * g_foot] / old;
  m->opt.timestep = dt;
  m->geom_solref[mjNREF * g_foot] = steps * dt;
  m->geom_solref[mjNREF * g_terrain] = steps * dt;
  return old;
}

int slom_contact_stride(mjModel* m, mjData* d, const double* tc, const double* pc, double* x, double* out) {
  int nv = m->nv;
  if (nv != 5 || m->nq != 5 || m->nu > SLOM_MAXNV) return out[Q_CODE] = -1;
  double q[SLOM_MAXNV], v[SLOM_MAXNV], a[SLOM_MAXNV], e[SLOM_MAXNV], xs[SLOM_MAXNV], q0[SLOM_MAXNV];
  double J[2 * SLOM_MAXNV], xz[2];
  double dt = tc[T_DT], L_to = tc[T_L_TO], dd = tc[T_D], H = tc[T_HEIGHT];
  int il = (int)tc[T_IV_LEG], al = (int)tc[T_A_LEG], warnings = (int)pc[P_CHECK_WARNINGS];
  long steps = 0;
  double nefc_takeoff = 0.0, nefc_flight3 = 0.0;
  int code = Q_LANDED;
  out[Q_CLOCK] = 0.0;
  for (int i = 0; i < nv; i++) { q[i] = d->qpos[i]; v[i] = d->qvel[i]; }
  out[Q_E_TAKEOFF_BEFORE] = energy(tc, pc, q, v);
  /* the take-off impact: contact off (the foot is free), the stop on */
  int n_takeoff = (int)x[X_TAKEOFF_STEPS];
  impact_start(m, d, x, tc, out, q, v, 0.0, 0, 1, n_takeoff, 1, dt);
  if (broken(m, d, warnings)) { code = Q_BROKEN; goto end; }
  for (int i = 0; i < m->nu; i++) d->ctrl[i] = 0.0;
  for (int s = 0; s < n_takeoff; s++) log_step(m, d, &steps, &nefc_takeoff);
  /* the leg actuator takes over at the stop: a deadbeat step puts the leg back on L_to */
  world_flags(m, d, x, out, 1, 0);
  for (int s = 0; s < 2; s++) {
    /* stepper.Stepper.leg_force(0) */
    d->ctrl[al] = 0.0;
    mj_forward(m, d);
    for (int i = 0; i < nv; i++) e[i] = 0.0;
    e[il] = 1.0;
    mj_solveM(m, d, xs, e, 1);
    d->ctrl[al] = (((0.0 - d->qpos[4]) / dt - d->qvel[il]) / dt - d->qacc[il]) / xs[il];
    log_step(m, d, &steps, &nefc_takeoff);
  }
  held_accel(m, d, tc);
  /* vy_b just after the impact: the flight is ballistic, extrapolated back to t = 0 */
  double vy = (d->qvel[1] + 0.5 * dt * d->qacc[1]) + tc[T_G] * d->time;
  out[Q_VY_B0] = vy;
  if (vy <= 0) { code = Q_NO_FLIGHT; goto end; }
  /* schedule.flight_times and long_flight */
  double T_est = 2.0 * vy / tc[T_G];
  double T1 = pc[P_PHASE1_FRACTION] * T_est, T2 = pc[P_T_A_MAX_FRACTION] * T_est;
  if (pc[P_T_A] <= T2) T2 = pc[P_T_A];
  if (!(T_est <= tc[T_T_MAX])) { code = Q_NO_PROGRESS; goto end; }
  double t2 = T1, t3 = T1 + T2, y_floor = pc[P_Y_GROUND] - 1e-6;
  /* phase 1: latched at the stop, the stop and the contact on (world.World.hold_at_stop) */
  double n1 = ceil((t2 - 0.5 * dt - d->time) / dt - 1e-9);
  world_flags(m, d, x, out, 1, 1);
  world_latch(m, d, x, tc, out, 0, 0.0);
  for (long s = 0; s < (long)n1; s++) mj_step(m, d);
  if (n1 > 0) steps += (long)n1;
  world_flags(m, d, x, out, 0, 0);
  int fc = flight_code(d->qpos, L_to, dd, y_floor);
  if (fc) { code = fc == 1 ? Q_FOOT_HIT_1 : Q_FELL_1; goto end; }
  held_accel(m, d, tc);
  for (int i = 0; i < nv; i++) { q[i] = d->qpos[i]; a[i] = d->qvel[i] + 0.5 * dt * d->qacc[i]; }
  out[Q_E_TAKEOFF_AFTER] = energy(tc, pc, q, a);
  world_latch(m, d, x, tc, out, 1, 0.0);
  /* phase 2: tracked, without the velocity correction (the contact engine's steps) */
  double n2 = ceil((t3 - d->time) / dt + 0.5 - 1e-9);
  fc = tracked(m, d, tc, pc, n2 > 0 ? (long)n2 : 0, 1, d->time, t2, T2, y_floor, &steps, 0);
  if (fc < 0) return out[Q_CODE] = -1;
  if (fc) { code = fc == 1 ? Q_FOOT_HIT_2 : Q_FELL_2; goto end; }
  out[Q_W_R_PEAK] = rotor_speed_peak(pc, T2);
  d->ctrl[(int)pc[P_A_WHEEL]] = 0.0;
  if (broken(m, d, warnings)) { code = Q_BROKEN; goto end; }
  foot(d->qpos, L_to, dd, xz);
  out[Q_FOOT_H] = xz[1] - H;
  if (out[Q_FOOT_H] <= 0) { code = Q_STEP_TOO_HIGH; goto end; }
  mjtNum* pos = m->geom_pos + 3 * (int)pc[P_G_TERRAIN];
  pos[0] = pc[P_TILE] * nearbyint(xz[0] / pc[P_TILE]);
  pos[2] = H - pc[P_R_FOOT] - pc[P_TERRAIN_HALF];
  /* phase 3 (landing._flight3): the contact off, latched at L_to - Delta s */
  world_flags(m, d, x, out, 0, 0);
  world_latch(m, d, x, tc, out, 0, -pc[P_DS]);
  double t_pred = slom_predict_touchdown(m, d, tc);
  if (!isfinite(t_pred)) { code = Q_NO_LANDING; goto end; }
  long nb = (long)(t_pred / dt) - 3;
  for (long s = 0; s < nb; s++) mj_step(m, d);
  if (nb > 0) steps += nb;
  double z0, t0;
  for (;;) {
    if (d->time - t3 > tc[T_T_MAX]) { code = Q_NO_LANDING; goto end; }
    foot(d->qpos, L_to, dd, xz);
    z0 = xz[1];
    for (int i = 0; i < nv; i++) q0[i] = d->qpos[i];
    t0 = d->time;
    log_step(m, d, &steps, &nefc_flight3);
    if (!(0 < d->qpos[2] && d->qpos[2] < M_PI)) { code = Q_FELL_3; goto end; }
    foot(d->qpos, L_to, dd, xz);
    if (xz[1] <= H) break;
  }
  /* the touchdown inside the step */
  double z1 = xz[1];
  if (broken(m, d, warnings)) { code = Q_BROKEN; goto end; }
  double alpha = (z0 - H) / (z0 - z1);
  double *q_td = out + Q_Q_TD, *v_td = out + Q_V_TD;
  for (int i = 0; i < nv; i++) {
    q_td[i] = q0[i] + alpha * (d->qpos[i] - q0[i]);
    v_td[i] = d->qvel[i] + (alpha - 0.5) * dt * d->qacc[i];
  }
  out[Q_T_FLIGHT3] = t0 + alpha * dt - t3;
  out[Q_E_LANDING_BEFORE] = energy(tc, pc, q_td, v_td);
  double t_event = out[Q_T_EVENT] = t0 + alpha * dt;
  if (x[X_STANCE_DT] > 0.0) {
    stance_clock(m, x, pc, x[X_STANCE_DT]);
    out[Q_CLOCK] = 1.0;
  }
  double dts = x[X_STANCE_DT] > 0.0 ? x[X_STANCE_DT] : dt;
  /* the landing impact the contact performs: latch released, contacts on, the stop off */
  impact_start(m, d, x, tc, out, q_td, v_td, t_event, 1, 0, (int)x[X_LAND + KL_N_IMPACT], 0, dts);
  if (broken(m, d, warnings)) { code = Q_BROKEN; goto end; }
  foot(d->qpos, L_to, dd, xz);
  out[Q_X_TD] = xz[0];
  out[Q_Z_TD] = xz[1];
  for (int i = 0; i < nv; i++) d->qpos[i] = q_td[i];
  foot_jacobian(m, d, (int)pc[P_S_FOOT], J);
  double vz = 0.0;
  for (int i = 0; i < nv; i++) vz += J[nv + i] * v_td[i];
  out[Q_VZ_TD] = fabs(vz);
  out[Q_T_TD] = d->time;
  for (int i = 0; i < m->nu; i++) d->ctrl[i] = 0.0;
  world_flags(m, d, x, out, 1, 0);
  double* k = x + X_LAND;
  k[K_Z_TD] = out[Q_Z_TD];
  k[K_T_TD] = out[Q_T_TD];
  k[KL_VZ_TD] = out[Q_VZ_TD];
  k[KL_DT] = dts;
  slom_contact_land(m, d, k, out + Q_L);
  if (out[Q_L + C_CODE] < 0) return out[Q_CODE] = -1;
  steps += (long)out[Q_L + C_STEPS];
end:
  out[Q_STEPS] = (double)steps;
  out[Q_NEFC_TAKEOFF] = nefc_takeoff;
  out[Q_NEFC_FLIGHT3] = nefc_flight3;
  return out[Q_CODE] = code;
}
