/* M(q), the bias C(q, qd) qd + G(q) and the inverse-dynamics torque of the 3-DOF IRB140, in C.

   GENERATED FILE, DO NOT EDIT. Regenerate with `python -m irb140.model.dynamics_codegen`
   (the same sympy expressions as mass_matrix_and_bias_k and torque_k in dynamics_generated.py,
   from the recursive Newton-Euler algorithm in newton_euler.py; sympy 1.14.0).

   p: the 35 numbers of RobotParameters.dynamic_vector(); k: the 65 constants
   irb140_hoisted_constants makes of them (RobotParameters.hoisted_vector()); q, qd, w (rad, rad/s)
   and a (rad/s^2): 3 doubles each. Included by the numeric core (src/irb140/core). */

#ifndef IRB140_DYNAMICS_GENERATED_H
#define IRB140_DYNAMICS_GENERATED_H

#include <math.h>

#define IRB140_HOISTED 65

/* The functions, in the one file that defines IRB140_DYNAMICS_IMPLEMENTATION before including
   this header (robot.c); the others see the number of constants only. */
#ifdef IRB140_DYNAMICS_IMPLEMENTATION

/* k = the hoisted constants of the 35 parameters p (a1, a2, a3, d1, g, then per link m, c, I) */
static void irb140_hoisted_constants(const double *p, double *k)
{
    const double a1 = p[0];
    const double a2 = p[1];
    const double g = p[4];
    const double m1 = p[5];
    const double cx1 = p[6];
    const double cz1 = p[8];
    const double Iyy1 = p[12];
    const double m2 = p[15];
    const double cx2 = p[16];
    const double cy2 = p[17];
    const double cz2 = p[18];
    const double Ixx2 = p[19];
    const double Ixy2 = p[20];
    const double Ixz2 = p[21];
    const double Iyy2 = p[22];
    const double Iyz2 = p[23];
    const double Izz2 = p[24];
    const double m3 = p[25];
    const double cx3 = p[26];
    const double cy3 = p[27];
    const double cz3 = p[28];
    const double Ixx3 = p[29];
    const double Ixy3 = p[30];
    const double Ixz3 = p[31];
    const double Iyy3 = p[32];
    const double Iyz3 = p[33];
    const double Izz3 = p[34];
    const double x0 = a1*m3;
    const double x1 = cx3*x0;
    const double x2 = 2*x1;
    const double x3 = cy2*m2;
    const double x4 = a1*x3;
    const double x5 = 2*x4;
    const double x6 = cy3*x0;
    const double x7 = 2*x6;
    const double x8 = a2*m3;
    const double x9 = cx3*x8;
    const double x10 = 4*x9;
    const double x11 = 2*x9;
    const double x12 = cy3*x8;
    const double x13 = 2*x12;
    const double x14 = g*m3;
    const double x15 = cx3*x14;
    const double x16 = Ixy3 - cx3*cy3*m3;
    const double x17 = -x16;
    const double x18 = Ixz3 - cx3*cz3*m3;
    const double x19 = -x18;
    const double x20 = Iyz3 - cy3*cz3*m3;
    const double x21 = cx2*m2;
    const double x22 = x21 + x8;
    const double x23 = a1*x22;
    const double x24 = -Ixz2 + cz2*x21 + cz3*x8;
    const double x25 = pow(cx3, 2)*m3;
    const double x26 = pow(cy3, 2)*m3;
    const double x27 = Izz3 + x25 + x26;
    const double x28 = Ixx3 - Iyy3 - x25 + x26;
    const double x29 = -x28;
    const double x30 = Ixy2 - cx2*cy2*m2 + x16;
    const double x31 = -x30;
    const double x32 = pow(cy2, 2)*m2;
    const double x33 = pow(a2, 2)*m3 + pow(cx2, 2)*m2;
    const double x34 = Iyy2 + Iyy3 + x25 + x33;
    const double x35 = -Ixx2 - Ixx3 - x26 - x32 + x34;
    const double x36 = pow(a1, 2);
    k[0] = -x2;
    k[1] = -x1;
    k[2] = x1;
    k[3] = x2;
    k[4] = -x5;
    k[5] = -x4;
    k[6] = x4;
    k[7] = x5;
    k[8] = -x7;
    k[9] = -x6;
    k[10] = x6;
    k[11] = x7;
    k[12] = -x10;
    k[13] = -x11;
    k[14] = -x9;
    k[15] = x9;
    k[16] = x11;
    k[17] = x10;
    k[18] = -4*x12;
    k[19] = -x13;
    k[20] = -x12;
    k[21] = x12;
    k[22] = x13;
    k[23] = -x15;
    k[24] = x15;
    k[25] = -g*x3;
    k[26] = cy3*x14;
    k[27] = 8*x17;
    k[28] = 4*x17;
    k[29] = 2*x17;
    k[30] = x17;
    k[31] = x16;
    k[32] = 2*x16;
    k[33] = 4*x16;
    k[34] = 8*x16;
    k[35] = 2*x19;
    k[36] = x19;
    k[37] = x18;
    k[38] = 2*x18;
    k[39] = -Iyz2 + cy2*cz2*m2;
    k[40] = -x20;
    k[41] = x20;
    k[42] = 2*x20;
    k[43] = -x23;
    k[44] = x23;
    k[45] = 2*x23;
    k[46] = -g*x22;
    k[47] = x24;
    k[48] = -x24;
    k[49] = x27;
    k[50] = 2*x29;
    k[51] = x29;
    k[52] = x28;
    k[53] = 2*x28;
    k[54] = 4*x28;
    k[55] = 4*x31;
    k[56] = 2*x31;
    k[57] = x31;
    k[58] = x30;
    k[59] = 2*x30;
    k[60] = Izz2 + x27 + x32 + x33;
    k[61] = 2*x35;
    k[62] = x35;
    k[63] = -x35;
    k[64] = Iyy1 + pow(cx1, 2)*m1 + pow(cz1, 2)*m1 + pow(cz2, 2)*m2 + pow(cz3, 2)*m3 + m2*x36 + m3*x36 + x34;
}

/* m = the upper triangle of M(q) row by row, (m11, m12, m13, m22, m23, m33) (kg m^2); b = C(q, qd) qd + G(q) (N m) */
static void irb140_mass_matrix_and_bias_k(const double *k, const double *q, const double *qd, double *m, double *b)
{
    const double qd1 = qd[0], qd2 = qd[1], qd3 = qd[2];
    const double k0 = k[0];
    const double k2 = k[2];
    const double k3 = k[3];
    const double k4 = k[4];
    const double k6 = k[6];
    const double k7 = k[7];
    const double k8 = k[8];
    const double k9 = k[9];
    const double k10 = k[10];
    const double k11 = k[11];
    const double k12 = k[12];
    const double k13 = k[13];
    const double k14 = k[14];
    const double k15 = k[15];
    const double k16 = k[16];
    const double k17 = k[17];
    const double k18 = k[18];
    const double k19 = k[19];
    const double k20 = k[20];
    const double k21 = k[21];
    const double k22 = k[22];
    const double k23 = k[23];
    const double k24 = k[24];
    const double k25 = k[25];
    const double k26 = k[26];
    const double k27 = k[27];
    const double k28 = k[28];
    const double k29 = k[29];
    const double k30 = k[30];
    const double k32 = k[32];
    const double k33 = k[33];
    const double k34 = k[34];
    const double k35 = k[35];
    const double k36 = k[36];
    const double k37 = k[37];
    const double k38 = k[38];
    const double k39 = k[39];
    const double k40 = k[40];
    const double k41 = k[41];
    const double k42 = k[42];
    const double k43 = k[43];
    const double k45 = k[45];
    const double k46 = k[46];
    const double k47 = k[47];
    const double k48 = k[48];
    const double k49 = k[49];
    const double k50 = k[50];
    const double k52 = k[52];
    const double k53 = k[53];
    const double k54 = k[54];
    const double k55 = k[55];
    const double k56 = k[56];
    const double k57 = k[57];
    const double k59 = k[59];
    const double k60 = k[60];
    const double k61 = k[61];
    const double k63 = k[63];
    const double k64 = k[64];
    const double C2 = cos(q[1]), S2 = sin(q[1]), C3 = cos(q[2]), S3 = sin(q[2]);
    const double x0 = S3*k13;
    const double x1 = C3*k8 + S3*k0;
    const double x2 = k45 + x1;
    const double x3 = C3*k50 + S3*k33;
    const double x4 = C3*(k22 + x3) + S3*k16 + k63;
    const double x5 = S3*k19;
    const double x6 = C3*k40 + S3*k36;
    const double x7 = C3*k36 + S3*k41;
    const double x8 = k39 + x7;
    const double x9 = qd2*qd3;
    const double x10 = pow(qd3, 2);
    const double x11 = C3*k41 + S3*k37;
    const double x12 = pow(qd2, 2);
    const double x13 = C3*k34 + S3*k54;
    const double x14 = C3*k54 + S3*k27;
    const double x15 = C3*k0 + S3*k11;
    const double x16 = S3*k22;
    const double x17 = C3*k28 + S3*k50;
    const double x18 = C3*(k13 + x17) + x16;
    const double x19 = k59 + x18;
    const double x20 = C3*k23 + S3*k26;
    const double x21 = C3*k26 + S3*k24;
    const double x22 = S3*k21;
    const double x23 = pow(qd1, 2);
    const double x24 = C3*k10 + S3*k2;
    const double x25 = C3*k2 + S3*k9;
    const double x26 = S3*k20;
    const double x27 = C3*(C3*k32 + S3*k52 + k15) + x26;
    m[0] = C2*(C2*x4 + C3*k3 + S2*(C3*(C3*k33 + S3*k53 + k16) + k56 + x5) + S3*k8 + k7) + C3*(C3*k52 + S3*k29 + k19) + S2*x2 + k64 + x0;
    m[1] = C2*(k48 + x6) + S2*x8;
    m[2] = C2*x6 + S2*x7;
    m[3] = C3*k19 + k60 + x0;
    m[4] = C3*k20 + S3*k14 + k49;
    m[5] = k49;
    b[0] = qd1*qd2*(C2*(C2*(C3*(k17 + x13) + S3*k18 + k55) + S2*(C3*(k18 + x14) + S3*k12 + k61) + x2) + S2*(k4 + x15) + x19) + qd1*qd3*(C2*(C2*(C3*(k16 + x13) + k28 + x5) + S2*(C3*(k19 + x14) + k50 + x0) + x1) + S2*x15 + k32 + x18) + x10*(C2*x7 + S2*x11) + x12*(C2*x8 + S2*(k47 + x11)) + x9*(C2*(C3*k35 + S3*k42) + S2*(C3*k42 + S3*k38));
    b[1] = C2*(k25 + x20) + S2*(k46 + x21) + x10*(C3*k14 + x22) + x23*(C2*(C2*x19 + S2*x4 + k43 + x24) + S2*(k6 + x25) + k57 + x27) + x9*(C3*k13 + x16);
    b[2] = C2*x20 + S2*x21 + x12*(C3*k15 + x26) + x23*(C2*(C2*(C3*(k14 + x17) + k32 + x22) + S2*(C3*(k21 + x3) + S3*k15 + k52) + x24) + S2*x25 + k30 + x27);
}

/* tau = M(q) a + C(q, qd) w + G(q) (N m) */
static void irb140_torque_k(const double *k, const double *q, const double *qd, const double *w, const double *a, double *tau)
{
    const double qd1 = qd[0], qd2 = qd[1], qd3 = qd[2];
    const double w1 = w[0], w2 = w[1], w3 = w[2];
    const double dd1 = a[0], dd2 = a[1], dd3 = a[2];
    const double k0 = k[0];
    const double k1 = k[1];
    const double k2 = k[2];
    const double k3 = k[3];
    const double k5 = k[5];
    const double k6 = k[6];
    const double k7 = k[7];
    const double k8 = k[8];
    const double k9 = k[9];
    const double k10 = k[10];
    const double k13 = k[13];
    const double k14 = k[14];
    const double k15 = k[15];
    const double k16 = k[16];
    const double k19 = k[19];
    const double k20 = k[20];
    const double k21 = k[21];
    const double k22 = k[22];
    const double k23 = k[23];
    const double k24 = k[24];
    const double k25 = k[25];
    const double k26 = k[26];
    const double k28 = k[28];
    const double k29 = k[29];
    const double k30 = k[30];
    const double k31 = k[31];
    const double k32 = k[32];
    const double k33 = k[33];
    const double k36 = k[36];
    const double k37 = k[37];
    const double k39 = k[39];
    const double k40 = k[40];
    const double k41 = k[41];
    const double k43 = k[43];
    const double k44 = k[44];
    const double k45 = k[45];
    const double k46 = k[46];
    const double k47 = k[47];
    const double k48 = k[48];
    const double k49 = k[49];
    const double k50 = k[50];
    const double k51 = k[51];
    const double k52 = k[52];
    const double k53 = k[53];
    const double k56 = k[56];
    const double k57 = k[57];
    const double k58 = k[58];
    const double k59 = k[59];
    const double k60 = k[60];
    const double k62 = k[62];
    const double k63 = k[63];
    const double k64 = k[64];
    const double C2 = cos(q[1]), S2 = sin(q[1]), C3 = cos(q[2]), S3 = sin(q[2]);
    const double x0 = C3*k40 + S3*k36;
    const double x1 = C3*k36 + S3*k41;
    const double x2 = C2*x0 + S2*x1;
    const double x3 = C3*k41 + S3*k37;
    const double x4 = C2*x1 + S2*x3;
    const double x5 = w3*x4;
    const double x6 = qd3*w2;
    const double x7 = k39 + x1;
    const double x8 = C2*(k48 + x0) + S2*x7;
    const double x9 = qd2*w2;
    const double x10 = S3*k20;
    const double x11 = C3*k33 + S3*k53;
    const double x12 = S3*k14;
    const double x13 = C3*k53 + S3*k28;
    const double x14 = C3*k9 + S3*k1;
    const double x15 = C3*k1 + S3*k10;
    const double x16 = S3*k21;
    const double x17 = C3*(C3*k29 + S3*k51 + k14) + x16;
    const double x18 = C2*(C2*(C3*(k15 + x11) + k29 + x10) + S2*(C3*(k20 + x13) + k51 + x12) + x14) + S2*x15 + k31 + x17;
    const double x19 = S3*k13;
    const double x20 = C3*k50 + S3*k33;
    const double x21 = C3*(k22 + x20) + S3*k16 + k63;
    const double x22 = C3*(k16 + x11) + S3*k19 + k56;
    const double x23 = C2*(C2*x22 + S2*(C3*(k19 + x13) + k62 + x19) + k44 + x14) + S2*(k5 + x15) + k58 + x17;
    const double x24 = C3*k23 + S3*k26;
    const double x25 = C3*k26 + S3*k24;
    const double x26 = C3*k20 + k49 + x12;
    const double x27 = C3*k14 + x16;
    const double x28 = w3*x27;
    const double x29 = C3*k28 + S3*k50;
    const double x30 = C3*k10 + S3*k2;
    const double x31 = C3*k2 + S3*k9;
    const double x32 = C3*(C3*k32 + S3*k52 + k15) + x10;
    const double x33 = qd1*w1;
    tau[0] = dd1*(C2*(C2*x21 + C3*k3 + S2*x22 + S3*k8 + k7) + C3*(C3*k52 + S3*k29 + k19) + S2*(C3*k8 + S3*k0 + k45) + k64 + x19) + dd2*x8 + dd3*x2 + qd1*w2*x23 + qd1*w3*x18 + qd2*w1*x23 + qd2*x5 + qd3*w1*x18 + qd3*x5 + x4*x6 + x9*(C2*x7 + S2*(k47 + x3));
    tau[1] = C2*(k25 + x24) + S2*(k46 + x25) + dd1*x8 + dd2*(C3*k19 + k60 + x19) + dd3*x26 + qd2*x28 + qd3*x28 + x27*x6 + x33*(C2*(C2*(C3*(k13 + x29) + S3*k22 + k59) + S2*x21 + k43 + x30) + S2*(k6 + x31) + k57 + x32);
    tau[2] = C2*x24 + S2*x25 + dd1*x2 + dd2*x26 + dd3*k49 + x33*(C2*(C2*(C3*(k14 + x29) + k32 + x16) + S2*(C3*(k21 + x20) + S3*k15 + k52) + x30) + S2*x31 + k30 + x32) + x9*(C3*k15 + x10);
}

#endif /* IRB140_DYNAMICS_IMPLEMENTATION */

#endif
