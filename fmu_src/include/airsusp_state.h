/*
 * The serialized FMU state of both kinds (fmi2SerializeFMUstate): this header, then the kind's own
 * bytes (the native FMU's saved state; pythonfmu's serialized slave state). The header records the
 * calling-sequence state and the time the state was saved in, the FMU it belongs to (a hash of its
 * GUID) and a checksum of the bytes after it, so that bytes of another FMU, of another version, cut
 * or changed are refused with the reason (airsusp_serial_problem) instead of being restored.
 * Header only, C99; no FMI types (the states are the FMI2SM_* bits of fmi2_state_machine.h).
 */
#ifndef AIRSUSP_STATE_H
#define AIRSUSP_STATE_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fmi2_state_machine.h"

/* 2: one header for both kinds, and the status layer's FNV-1a with the standard offset basis;
   3: the models' states hold the chambers' energy balance (thermal) and the dissipated work E_diss;
   4: the thermal chamber states are the adiabat's E_i (nonlinear) and theta_s,i (linearized), not U_i, theta_i;
   5: the state holds the host's relative tolerance of the sub-steps (fmi2SetupExperiment) */
#define AIRSUSP_SERIAL_VERSION 5u
static const char AIRSUSP_SERIAL_MAGIC[8] = {'A', 'I', 'R', 'S', 'U', 'S', 'P', 'S'};

typedef struct {
    char magic[8];
    uint32_t version;
    int32_t state;          /* the FMI2SM_* state it was saved in */
    double time;            /* the instance's time [s] */
    double last_successful; /* end of the last completed step [s] */
    uint64_t guid_hash;     /* airsusp_fnv1a of the FMU's GUID */
    uint64_t size;          /* bytes after the header */
    uint64_t checksum;      /* airsusp_fnv1a of those bytes */
} airsusp_serial_header;

/* FNV-1a, 64 bit: offset basis 14695981039346656037, prime 1099511628211 */
static inline uint64_t airsusp_fnv1a(const void *data, size_t n) {
    const unsigned char *p = (const unsigned char *)data;
    uint64_t h = 14695981039346656037ULL;
    size_t i;
    for (i = 0; i < n; i++) h = (h ^ p[i]) * 1099511628211ULL;
    return h;
}

static inline uint64_t airsusp_guid_hash(const char *guid) { return airsusp_fnv1a(guid, strlen(guid)); }

/* The header of the `size` bytes at `body`, saved in machine state `state` at `time` [s]. */
static inline airsusp_serial_header airsusp_serial_header_of(int state, double time, double last_successful,
                                                             uint64_t guid_hash, const void *body, size_t size) {
    airsusp_serial_header hd;
    memset(&hd, 0, sizeof hd);
    memcpy(hd.magic, AIRSUSP_SERIAL_MAGIC, sizeof hd.magic);
    hd.version = AIRSUSP_SERIAL_VERSION;
    hd.state = (int32_t)state;
    hd.time = time;
    hd.last_successful = last_successful;
    hd.guid_hash = guid_hash;
    hd.size = (uint64_t)size;
    hd.checksum = airsusp_fnv1a(body, size);
    return hd;
}

/* Why `b` of `n` bytes is not a serialized state of the FMU whose GUID hashes to guid_hash, or NULL
   when it is one (its header is then in *hd and its own bytes follow at b + sizeof *hd). */
static inline const char *airsusp_serial_problem(const char *b, size_t n, uint64_t guid_hash,
                                                 airsusp_serial_header *hd) {
    if (!b) return "serializedState is NULL";
    if (n < sizeof *hd) return "shorter than the header of a serialized state";
    memcpy(hd, b, sizeof *hd);
    if (memcmp(hd->magic, AIRSUSP_SERIAL_MAGIC, sizeof hd->magic) != 0) return "no airsusp state header";
    if (hd->version != AIRSUSP_SERIAL_VERSION) return "a state of another version of this FMU";
    if (hd->guid_hash != guid_hash) return "a state of another FMU (its GUID differs)";
    if (hd->size != n - sizeof *hd) return "its length does not match its header";
    if (hd->checksum != airsusp_fnv1a(b + sizeof *hd, n - sizeof *hd)) return "its checksum does not match (corrupted)";
    if (!(hd->state & FMI2SM_SETTLED) || (hd->state & (hd->state - 1)) || !isfinite(hd->time))
        return "its machine state or time is not valid";
    return NULL;
}

#endif
