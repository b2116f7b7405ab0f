"""A rig's loop through the C ABI from Python's ctypes (docs/guide/deploy.md).

    python3 ctypes_loop.py LIBRARY SYSTEM OPTIONS SAMPLES

LIBRARY is libunderactuated_capi.so (the cdylib of capi/); prints one line per sample: t, the
torques, the mode, the update's return code, each number in its round-trip form. The plant
stands in for the rig (its encoders, and the computation delay of --rig's `delay=`), as in
capi/examples/loop.c.
"""

import ctypes
import re
import sys

UA_OK, UA_BRAKE, UA_FAULT = 0, 1, -1
MODES = ["swing", "excite", "braking", "caught", "fault"]


def load(path):
    lib = ctypes.CDLL(path)
    vp, cp, dp, ip = ctypes.c_void_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
    sig = {
        "ua_controller_new": (vp, [cp, cp, cp, ctypes.c_size_t]),
        "ua_controller_free": (None, [vp]),
        "ua_controller_active": (ctypes.c_int, [vp]),
        "ua_controller_period": (ctypes.c_double, [vp]),
        "ua_controller_reset": (ctypes.c_int, [vp, ctypes.c_double, dp]),
        "ua_controller_update": (ctypes.c_int, [vp, ctypes.c_double, dp, dp, ip]),
        "ua_controller_fault": (ctypes.c_int, [vp, cp, ctypes.c_size_t]),
        "ua_plant_new": (vp, [cp, cp, cp, ctypes.c_size_t]),
        "ua_plant_free": (None, [vp]),
        "ua_plant_read": (ctypes.c_int, [vp, dp, dp]),
        "ua_plant_brake": (ctypes.c_int, [vp, ctypes.c_int]),
        "ua_plant_step": (ctypes.c_int, [vp, ctypes.c_double, dp, dp, dp]),
        "ua_plant_error": (ctypes.c_int, [vp, cp, ctypes.c_size_t]),
    }
    for name, (res, args) in sig.items():
        f = getattr(lib, name)
        f.restype, f.argtypes = res, args
    return lib


def main(argv):
    if len(argv) != 5:
        print(__doc__, file=sys.stderr)
        return 2
    lib = load(argv[1])
    system, options, samples = argv[2].encode(), argv[3].encode(), int(argv[4])
    m = re.search(r"delay=(\d+)", argv[3])
    delay = int(m.group(1)) if m else 0
    err = ctypes.create_string_buffer(2048)
    c = lib.ua_controller_new(system, options, err, len(err))
    if not c:
        print("ua_controller_new:", err.value.decode(), file=sys.stderr)
        return 1
    p = lib.ua_plant_new(system, options, err, len(err))
    if not p:
        print("ua_plant_new:", err.value.decode(), file=sys.stderr)
        lib.ua_controller_free(c)
        return 1
    n = lib.ua_controller_active(c)
    dt = lib.ua_controller_period(c)
    q = (ctypes.c_double * (n + 1))()
    qdot = (ctypes.c_double * (n + 1))()
    u = (ctypes.c_double * n)()
    mode = ctypes.c_int()
    in_flight = []  # (torques, brake) of the last `delay` samples, oldest first
    status = 0
    lib.ua_plant_read(p, q, qdot)
    lib.ua_controller_reset(c, 0.0, q)
    out = []
    for k in range(samples):
        t = k * dt
        rc = lib.ua_controller_update(c, t, q, u, ctypes.byref(mode))
        out.append(",".join([repr(t)] + [repr(x) for x in u] + [str(mode.value), str(rc)]))
        if rc < 0:
            lib.ua_controller_fault(c, err, len(err))
            print(f"t = {t} s: {err.value.decode()}", file=sys.stderr)
            status = 0 if rc == UA_FAULT else 1
            break
        in_flight.append((list(u), rc == UA_BRAKE))
        acting, brake = in_flight.pop(0) if len(in_flight) > delay else ([0.0] * n, False)
        lib.ua_plant_brake(p, int(brake))
        if lib.ua_plant_step(p, dt, (ctypes.c_double * n)(*acting), q, qdot) != UA_OK:
            lib.ua_plant_error(p, err, len(err))
            print(f"t = {t} s: {err.value.decode()}", file=sys.stderr)
            status = 1
            break
    print("\n".join(out))
    lib.ua_plant_free(p)
    lib.ua_controller_free(c)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv))
