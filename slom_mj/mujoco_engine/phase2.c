/* Flight phase 2 of the MuJoCo engine inside MuJoCo's own step: a control callback
 * (mjcb_control) that applies the deadbeat leg force and the wheel torque of each step.
 *
 * It computes exactly what the engine's Python loop computes between mj_step1 and
 * mj_step2 (Stepper.tracked_step), in the same floating-point operations and order, so
 * the two give bit-identical strides.  Its state lives in the MjData's userdata, so each
 * MjData carries its own and one callback serves every thread; a MjData whose userdata
 * does not start with SLOM_MAGIC is left alone.
 *
 * It also makes the engine's check of every eighth step (the foot below the take-off
 * ground, the leg outside (0, pi)) on the state it sees, and records the first step count
 * that fails it, so the engine can step many steps a call and still stop where its loop
 * would have (it replays up to that count from its saved state).
 *
 * userdata layout: [magic, k (next step), n (steps), dt, leg qpos index, leg dof, rotor
 * dof, leg actuator, wheel actuator, floor, L_to, d, correct velocity terms (0/1), failed
 * at], then the n leg targets,
 * then the n wheel torques.  qpos is (x, z, pitch, rotor, l - L_to) (model.Coordinates).
 * Build: cc -O2 -ffp-contract=off -shared -fPIC (see native.py). */
#include <math.h>
#include <mujoco/mujoco.h>

#define SLOM_MAGIC 5107.0
#define SLOM_MAXNV 64

enum { U_MAGIC, U_K, U_N, U_DT, U_IQ_LEG, U_IV_LEG, U_IV_ROTOR, U_A_LEG, U_A_WHEEL, U_FLOOR, U_L_TO,
       U_D, U_CORRECT, U_FAILED, U_HEADER };

int slom_phase2_header(void) { return U_HEADER; }

void slom_phase2_control(const mjModel* m, mjData* d) {
  if (m->nuserdata < U_HEADER) return;
  mjtNum* u = d->userdata;
  if (u[U_MAGIC] != SLOM_MAGIC) return;
  int k = (int)u[U_K], n = (int)u[U_N], nv = m->nv;
  if (k > 0 && k % 8 == 0 && u[U_FAILED] == 0.0) {
    /* the state after k steps: the engine's checks, in its own arithmetic (lagrangian.foot_y) */
    const mjtNum* q = d->qpos;
    mjtNum th = q[2], l = q[4] + u[U_L_TO];
    mjtNum foot_y = q[1] - l * sin(th) - u[U_D] * cos(th);
    if (foot_y < u[U_FLOOR] || !(0 < th && th < M_PI)) u[U_FAILED] = k;
  }
  if (k >= n || nv > SLOM_MAXNV || m->nuserdata < U_HEADER + 2 * n) return;
  int iq = (int)u[U_IQ_LEG], iv = (int)u[U_IV_LEG], ir = (int)u[U_IV_ROTOR];
  int al = (int)u[U_A_LEG], aw = (int)u[U_A_WHEEL];
  mjtNum dt = u[U_DT];
  const mjtNum* targets = u + U_HEADER;
  const mjtNum* torques = targets + n;
  mjtNum rhs[2 * SLOM_MAXNV], sol[2 * SLOM_MAXNV];

  d->ctrl[aw] = torques[k];
  if (u[U_CORRECT] != 0.0) {
    /* MuJoCo's step evaluates the velocity-dependent forces at the stored velocity, half a
     * step behind the step's time, which leaves a stride first order in the timestep: apply
     * their difference from the forces at the velocity of the step's own time, v + dt/2 a
     * (a: the previous step's acceleration), as an applied force (Stepper.correct_velocity) */
    mjtNum vs[SLOM_MAXNV], bt[SLOM_MAXNV];
    for (int i = 0; i < nv; i++) {
      vs[i] = d->qvel[i];
      d->qvel[i] = vs[i] + 0.5 * dt * d->qacc[i];
    }
    mj_comVel(m, d);
    mj_rne(m, d, 0, bt);
    for (int i = 0; i < nv; i++) d->qvel[i] = vs[i];
    mj_comVel(m, d);
    for (int i = 0; i < nv; i++) d->qfrc_applied[i] = d->qfrc_bias[i] - bt[i];
  }
  /* the smooth forces (no constraint is active in phase 2), and the leg's unit vector */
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
}

/* The pinned stance (pinned.stance_loop) in C: the loop of the Python path, step by step in
 * the same operations and order, so the two give bit-identical strides.  Each step: the
 * forward dynamics, the ground's force on the foot (the leg's interaction force after
 * mj_rnePostConstraint), the peak of |R_x / R_y| and the first time it exceeds mu, then one
 * RK4 step of the stance model (mj_step less its repeated forward); until the foot lifts (R_y <= 0), the leg reaches L_to from
 * below (not for a natural take-off), the leg leaves (0, pi), the stance outlasts t_max, or
 * MuJoCo's state is non-finite or warns.  `out` (slom_stance_out_size() numbers): what the
 * Python loop holds when it ends, in the order of the S_ names. */
enum { S_CODE, S_STEPS, S_FR, S_SLIP_T, S_RY, S_HAS_PREV, S_R_PREV, S_QB_PREV,
       S_Q0 = S_QB_PREV + 2, S_V0 = S_Q0 + 3, S_A0 = S_V0 + 3, S_T0 = S_A0 + 3, S_N };
enum { STANCE_LIFTED = 1, STANCE_TAKEOFF, STANCE_FELL, STANCE_TIMEOUT, STANCE_BROKEN };

int slom_stance_out_size(void) { return S_N; }

static int stance_broken(const mjModel* m, const mjData* d) {
  for (int i = 0; i < m->nq; i++) if (!isfinite(d->qpos[i])) return 1;
  for (int i = 0; i < m->nv; i++) if (!isfinite(d->qvel[i])) return 1;
  for (int i = 0; i < mjNWARNING; i++) if (d->warning[i].number) return 1;
  return 0;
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
    if (stance_broken(m, d)) { code = STANCE_BROKEN; break; }
    if (!natural && out[S_Q0 + 1] < 0.0 && 0.0 <= d->qpos[1]) { code = STANCE_TAKEOFF; break; }
    if (!(0.0 < d->qpos[0] && d->qpos[0] < M_PI)) { code = STANCE_FELL; break; }
    if (d->time - t_td > t_max) { code = STANCE_TIMEOUT; break; }
  }
  out[S_CODE] = code;
  out[S_STEPS] = (double)steps;
  out[S_FR] = fr;
  out[S_SLIP_T] = slip_t;
  out[S_RY] = R_y;
}
