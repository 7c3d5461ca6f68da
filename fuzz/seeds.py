#!/usr/bin/env python3
"""Writes the committed seed corpus of fuzz target fmi_calls (seeds/fmi_calls/).

The encoding is the one of conformance/src/drive.rs: first byte the model (even FD, odd plant),
then per call an opcode and its argument bytes."""
import pathlib

SETUP, ENTER, EXIT, STEP = 0, 1, 2, 3
SET_REAL, SET_INT, SET_BOOL, SET_STR = 4, 5, 6, 7
GET_REAL, GET_INT, GET_BOOL, GET_STR = 8, 9, 10, 11
GET_STATE, SET_STATE, FREE_STATE, SERIALIZE = 12, 13, 14, 15
DESER_BLOB, DESER_RAW, DESER_REWRAP = 16, 17, 18
RESET, TERMINATE, DEBUG_LOGGING, STATUS, UNSUPPORTED, INSTANTIATE = 19, 20, 21, 22, 23, 24


def init():
    return [SETUP, 0, 0, ENTER, EXIT]


def steps(n, h_sel=0):
    return [STEP, 1, h_sel, 1] * n


def session(model):
    return bytes(
        [model]
        + init()
        + steps(20)
        + [GET_STATE, 0, SERIALIZE, 0, 1, DESER_BLOB, 0, 0, 1, SET_STATE, 1]
        + steps(5, 1)
        + [SET_STATE, 0, GET_REAL, 4, 0, 1, 2, 3, 4, TERMINATE, RESET]
    )


seeds = {
    "fd_session": session(0),
    "plant_session": session(1),
    # NaN/Inf inputs and parameters, out-of-range integers, NULL arrays, unknown references.
    "fd_bad_values": bytes(
        [0, SET_REAL, 3, 0, 9, 17, 25, 8, 9, 10, SET_INT, 2, 0, 9, 17, 7, 8]
        + [SET_REAL, 2, 2, 9, 17, RESET, GET_REAL, 1, 0, 0xF8]
        + init()
        + [SET_REAL, 2, 0, 1, 9, 8, 10]
        + steps(3)
        + [SET_BOOL, 1, 0, 9, 1, SET_STR, 1, 0, 0, 0]
    ),
    "plant_bad_values": bytes(
        [1, SET_REAL, 4, 0, 9, 17, 25, 33, 11, 12, 13, 14, SET_INT, 1, 0, 9, 8]
        + [RESET]
        + init()
        + [SET_REAL, 1, 0, 1, 10]
        + steps(3)
    ),
    # Calls in the wrong state, bad time arguments, stop time.
    "fd_time": bytes(
        [0, STEP, 1, 0, 1, EXIT, RESET, SETUP, 0, 1, ENTER, EXIT]
        + steps(5)
        + [STEP, 1, 3, 1, RESET, SETUP, 0, 1, ENTER, EXIT]
        + [STEP, 0, 1, 0, 1, RESET]
        + init()
        + [STEP, 1, 5, 1, RESET]
        + init()
        + steps(12, 2)
    ),
    # FMU states: serialize, corrupt, re-wrap, foreign bytes, bogus pointers.
    "plant_states": bytes(
        [1]
        + init()
        + steps(4)
        + [GET_STATE, 0, GET_STATE, 1, SERIALIZE, 1, 1, DESER_BLOB, 0, 1, 5, 0, 0, 0, 2]
        + [RESET, DESER_REWRAP, 0] + [1, 7, 0, 0, 0, 1, 3] + [0] * 9 + [2]
        + [SET_STATE, 2, SET_STATE, 0xFD, RESET, DESER_RAW, 0, 8] + list(b"RSFMI2ST") + [3]
        + [FREE_STATE, 0, FREE_STATE, 0xFF, SET_STATE, 1]
        + steps(3)
    ),
    "fd_states": bytes(
        [0]
        + init()
        + steps(4)
        + [GET_STATE, 0, SERIALIZE, 0, 1, DESER_REWRAP, 0] + [2, 40, 0, 0, 0, 0, 9, 3, 0, 0, 0, 1] + [0] * 4 + [1]
        + [SET_STATE, 1]
        + steps(3)
    ),
    # Instantiate with bad arguments, logging categories, status queries, unsupported calls.
    "fd_instantiate_logging": bytes(
        [0, INSTANTIATE, 5, STEP, 1, 0, 1, INSTANTIATE, 6, INSTANTIATE, 7, INSTANTIATE, 3,
         INSTANTIATE, 2, INSTANTIATE, 1]
        + init()
        + steps(2)
        + [INSTANTIATE, 4, DEBUG_LOGGING, 2, 1, 2, 1, DEBUG_LOGGING, 1, 4, 1]
        + [RESET, DEBUG_LOGGING, 1, 5, 1, RESET]
        + init()
        + [DEBUG_LOGGING, 0, 1]
        + steps(3)
        + [STATUS, 1, 1, 0, STATUS, 3, 1, 1, STATUS, 2, 1, 4, UNSUPPORTED, 0, UNSUPPORTED, 3]
    ),
}

out = pathlib.Path(__file__).parent / "seeds" / "fmi_calls"
out.mkdir(parents=True, exist_ok=True)
for name, data in seeds.items():
    (out / name).write_bytes(data)
print(f"{len(seeds)} seeds in {out}")
