/*
 * The exact optimum of the discretised time-optimal problem on a chain of stages.
 *
 * x_0 .. x_n (x = sd^2 at the gridpoints), interval k of length D_k traversed in
 * 2 D_k / (sqrt(x_k) + sqrt(x_k+1)) (sdd constant on it), rows A_r x_k + B_r x_k+1 <= C_r on the
 * interval k_r of each row. The traversal time is convex in x (1 / (concave > 0)), the rows
 * linear: one optimum, found by a primal-dual interior-point method (Mehrotra's predictor and
 * corrector) from a strictly feasible start, each Newton step a tridiagonal solve. Where a higher
 * x_k forces a lower x_k+1 (rows at interior sub-samples), it is shorter than the greedy pass's.
 */
#ifndef IRB140_CHAIN_H
#define IRB140_CHAIN_H

/* Minimise the traversal time over the x not held (held[k] != 0), from x, strictly inside every
   row (x is overwritten with the optimum). span: D_k (n). stage: k_r of each of the m rows.
   Returns the iterations taken (>= 0), -1 where the start is not strictly feasible or a free
   x is not positive, -2 where it did not converge in max_iter (x is then the last iterate, still
   strictly feasible). Converged: the mean complementarity below tol times the time per row, and
   the dual residual below tol times the gradient. */
long irb_chain_optimum(const double *span, long n, const long *stage, const double *A, const double *B,
                       const double *C, long m, const unsigned char *held, double tol, long max_iter, double *x);

/* The traversal time 2 D_k / (sqrt(x_k) + sqrt(x_k+1)) summed (s). */
double irb_chain_time(const double *span, long n, const double *x);

#endif
