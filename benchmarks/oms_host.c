/* OMSimulator's own stepping of an SSP package, timed (benchmarks/realtime.py compiles and runs it).

   Usage: oms_host PACKAGE.ssp STOP_TIME
   Imports the package with OMSimulator's C API, instantiates and initialises it, then times
   oms_stepUntil(STOP_TIME) alone (no result file) and prints "steps_s WALL_SECONDS". */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "OMSimulator/OMSimulator.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s PACKAGE.ssp STOP_TIME\n", argv[0]);
        return 2;
    }
    const double stop = atof(argv[2]);
    char *cref = NULL;
    oms_setLoggingLevel(0);
    if (oms_importFile(argv[1], &cref) != oms_status_ok || !cref) {
        fprintf(stderr, "oms_host: cannot import %s\n", argv[1]);
        return 3;
    }
    oms_setResultFile(cref, "", 0);
    oms_setStopTime(cref, stop);
    if (oms_instantiate(cref) != oms_status_ok || oms_initialize(cref) != oms_status_ok) {
        fprintf(stderr, "oms_host: cannot instantiate and initialise %s\n", cref);
        return 3;
    }
    const double started = now();
    const oms_status_enu_t status = oms_stepUntil(cref, stop);
    const double elapsed = now() - started;
    oms_terminate(cref);
    oms_delete(cref);
    printf("%.9f\n", elapsed);
    return status == oms_status_ok ? 0 : 1;
}
