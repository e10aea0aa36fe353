#include <mujoco/mujoco.h>

/* The error-guard shim (src/shim.c). Every entry point that can reach mju_error() runs inside
   setjmp there, so a MuJoCo error returns a non-zero code instead of exiting the process. No Rust
   frame is ever jumped over: the jump starts and lands inside the shim's C code. */

/* Installs tread's error and warning handlers (idempotent). */
void tread_install_handlers(void);
/* Copies the calling thread's last error message (empty if none) into buf, NUL-terminated. */
void tread_last_error(char* buf, int len);
/* Returns and clears the calling thread's count of MuJoCo warnings; the last message goes to buf. */
int tread_take_warnings(char* buf, int len);

/* Guarded calls: return 0 on success, 1 if MuJoCo raised an error (message: tread_last_error). */
int tread_make_data(const mjModel* m, mjData** out);
int tread_step(const mjModel* m, mjData* d);
int tread_step_n(const mjModel* m, mjData* d, int n);
int tread_forward(const mjModel* m, mjData* d);
int tread_reset_data(const mjModel* m, mjData* d);
int tread_copy_data(mjData* dest, const mjModel* m, const mjData* src);

/* The same stepping loop as tread's Rust propagation, in plain C, for benchmarking the wrapper:
   set ctrl[0..nu] to ctrl, then mj_step n times, unguarded. */
void tread_c_step_loop(const mjModel* m, mjData* d, const mjtNum* ctrl, int n);
