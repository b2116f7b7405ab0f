/* A rig's 1 kHz loop through the C ABI: the controller and the simulator's plant of one system
 * under one set of options (the words of `underactuated simulate`), from the plant's initial
 * state. Prints one line per sample: t, the torques u_1.., the mode, the update's return code
 * (every number with 17 significant digits, so that it reads back to the same double).
 *
 *   cc loop.c -I../include -L<dir> -lunderactuated_capi -o loop
 *   ./loop rotary-pendulum '--from-rest --rig "rate=1000 encoder=2048 delay=1"' 20000
 *
 * On a rig, ua_plant_read and ua_plant_step are the encoders and the motor; here the plant
 * also stands in for the rig's computation delay (the `delay` key of --rig): the command of
 * sample k acts from sample k + delay, as in the simulator. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "underactuated.h"

#define MAX_JOINTS 9
#define MAX_DELAY 100

/* The `delay=` of a --rig text inside the options, 0 without one. */
static int rig_delay(const char *options) {
    const char *d = strstr(options, "delay=");
    return d ? atoi(d + 6) : 0;
}

int main(int argc, char **argv) {
    if (argc != 4) {
        fprintf(stderr, "usage: loop SYSTEM OPTIONS SAMPLES\n");
        return 2;
    }
    const char *system = argv[1], *options = argv[2];
    long samples = atol(argv[3]);
    int delay = rig_delay(options);
    char err[2048];
    ua_controller *c = ua_controller_new(system, options, err, sizeof err);
    if (!c) {
        fprintf(stderr, "ua_controller_new: %s\n", err);
        return 1;
    }
    ua_plant *p = ua_plant_new(system, options, err, sizeof err);
    if (!p) {
        fprintf(stderr, "ua_plant_new: %s\n", err);
        ua_controller_free(c);
        return 1;
    }
    int n = ua_controller_active(c);
    double dt = ua_controller_period(c);
    if (n < 1 || n + 1 > MAX_JOINTS || dt <= 0 || delay < 0 || delay > MAX_DELAY) {
        fprintf(stderr, "loop: %d active joints, period %g s, delay %d: not a rig this loop runs\n", n, dt, delay);
        return 1;
    }
    double q[MAX_JOINTS], qdot[MAX_JOINTS], u[MAX_JOINTS];
    /* The commands in flight: the last delay + 1, newest at `sent % (delay + 1)`. */
    double queue[MAX_DELAY + 1][MAX_JOINTS] = {{0}};
    int queued_brake[MAX_DELAY + 1] = {0};
    int status = 0;
    ua_plant_read(p, q, qdot);
    ua_controller_reset(c, 0.0, q);
    for (long k = 0; k < samples; k++) {
        double t = (double)k * dt;
        int mode = 0;
        int rc = ua_controller_update(c, t, q, u, &mode);
        printf("%.17g", t);
        for (int j = 0; j < n; j++) printf(",%.17g", u[j]);
        printf(",%d,%d\n", mode, rc);
        if (rc < 0) {
            ua_controller_fault(c, err, sizeof err);
            fprintf(stderr, "t = %g s: %s\n", t, err);
            status = rc == UA_FAULT ? 0 : 1;
            break;
        }
        int slot = (int)(k % (delay + 1));
        memcpy(queue[slot], u, sizeof(double) * n);
        queued_brake[slot] = rc == UA_BRAKE;
        /* The command acting from now: the one computed `delay` samples ago (none before). */
        int acting = (int)((k + 1) % (delay + 1));
        const double *u_now = queue[acting];
        int brake_now = queued_brake[acting];
        if (k < delay) {
            static const double zero[MAX_JOINTS] = {0};
            u_now = zero;
            brake_now = 0;
        }
        ua_plant_brake(p, brake_now);
        if (ua_plant_step(p, dt, u_now, q, qdot) != UA_OK) {
            ua_plant_error(p, err, sizeof err);
            fprintf(stderr, "t = %g s: %s\n", t, err);
            status = 1;
            break;
        }
    }
    ua_plant_free(p);
    ua_controller_free(c);
    return status;
}
