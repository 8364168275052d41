/* The numeric core of the IRB140 loop: plain C99, no Python.

   One source serves both faces: the Python package binds it (irb140._core, src/irb140/_core.c)
   and the native FMUs link it (fmus/native). Every hot formula of the closed loop is written here
   once: the generated dynamics (dynamics_generated.h), the arm's kinematics (robot.h), the path
   geometry (path.h), the velocity profiles' evaluation and time laws (profile.h), the motion
   generator (motion.h), the plant (plant.h), the sensor (sensor.h) and the control laws
   (control.h).

   Conventions: SI units (m, rad, s, N m), vectors of 3 doubles, functions returning an int
   return IRB_OK (0) or an irb_status below; nothing allocates, nothing prints. */

#ifndef IRB140_CORE_H
#define IRB140_CORE_H

#include <math.h>
#include <stddef.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

typedef enum {
    IRB_OK = 0,
    IRB_UNREACHABLE = 1,    /* a tool point outside the arm's reach */
    IRB_SINGULAR = 2,       /* the Jacobian is singular there */
    IRB_CHATTER = 3,        /* too many friction or stop events in one step */
    IRB_BAD_ARGUMENT = 4,   /* a value outside what the function accepts */
    IRB_DIVISION = 5        /* a profile at rest where a time to cross is needed */
} irb_status;

/* A short English sentence for a status (static storage). */
const char *irb_status_text(int status);

#endif
