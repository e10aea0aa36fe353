/* Error guard for MuJoCo. MuJoCo's default error handler prints, writes MUJOCO_LOG.TXT into the
   current folder and calls exit(); a user handler that returns lets MuJoCo carry on with broken
   state. Here the handler longjmps back to the guarded call of the same thread, so the error
   becomes a return code. The jump never crosses a Rust frame: setjmp and longjmp are both in C
   below, with only MuJoCo's own C frames between them. After an error the mjData's stack is in
   an unknown state; the Rust wrapper resets the data before it is used again. */
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
#include <mujoco/mujoco.h>

#define TREAD_MSG_LEN 1024

static _Thread_local jmp_buf* guard_env = NULL;
static _Thread_local char last_error[TREAD_MSG_LEN];
static _Thread_local char last_warning[TREAD_MSG_LEN];
static _Thread_local int warning_count = 0;

static void copy_msg(char* dst, const char* src) {
  if (!src) src = "(no message)";
  strncpy(dst, src, TREAD_MSG_LEN - 1);
  dst[TREAD_MSG_LEN - 1] = '\0';
}

static void on_error(const char* msg) {
  copy_msg(last_error, msg);
  if (guard_env) {
    longjmp(*guard_env, 1);
  }
  /* An error outside any guarded call: continuing would run MuJoCo on broken state and exit()
     would skip Rust's cleanup. Report and abort; the wrapper routes every erroring call through a
     guard, so reaching this is a bug in tread. */
  fprintf(stderr, "tread: unguarded MuJoCo error: %s\n", last_error);
  fflush(stderr);
  abort();
}

static void on_warning(const char* msg) {
  copy_msg(last_warning, msg);
  warning_count++;
}

void tread_install_handlers(void) {
  mju_user_error = on_error;
  mju_user_warning = on_warning;
}

void tread_last_error(char* buf, int len) {
  if (len <= 0) return;
  strncpy(buf, last_error, (size_t)len - 1);
  buf[len - 1] = '\0';
}

int tread_take_warnings(char* buf, int len) {
  int n = warning_count;
  if (len > 0) {
    strncpy(buf, n ? last_warning : "", (size_t)len - 1);
    buf[len - 1] = '\0';
  }
  warning_count = 0;
  return n;
}

/* Runs BODY under a guard; evaluates to 0 on success, 1 after a MuJoCo error. */
#define GUARDED(BODY)                          \
  do {                                         \
    jmp_buf env;                               \
    jmp_buf* saved = guard_env;                \
    last_error[0] = '\0';                      \
    if (setjmp(env) == 0) {                    \
      guard_env = &env;                        \
      BODY;                                    \
      guard_env = saved;                       \
      return 0;                                \
    }                                          \
    guard_env = saved;                         \
    return 1;                                  \
  } while (0)

int tread_make_data(const mjModel* m, mjData** out) {
  *out = NULL;
  GUARDED(*out = mj_makeData(m));
}

int tread_step(const mjModel* m, mjData* d) { GUARDED(mj_step(m, d)); }

int tread_step_n(const mjModel* m, mjData* d, int n) {
  GUARDED(for (int i = 0; i < n; i++) mj_step(m, d));
}

int tread_forward(const mjModel* m, mjData* d) { GUARDED(mj_forward(m, d)); }

int tread_reset_data(const mjModel* m, mjData* d) { GUARDED(mj_resetData(m, d)); }

int tread_copy_data(mjData* dest, const mjModel* m, const mjData* src) {
  GUARDED(mj_copyData(dest, m, src));
}

void tread_c_step_loop(const mjModel* m, mjData* d, const mjtNum* ctrl, int n) {
  for (int j = 0; j < m->nu; j++) d->ctrl[j] = ctrl[j];
  for (int i = 0; i < n; i++) mj_step(m, d);
}
