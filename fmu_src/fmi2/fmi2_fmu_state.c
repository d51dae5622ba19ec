/*
 * The native FMI 2.0 layer's FMU state: get, set and free it, and its serialized form (the header of
 * airsusp_state.h, which both kinds share, then the saved instance). fmi2_cs.c includes this file (one
 * translation unit); it is in sources/ but not a <SourceFiles> entry.
 */
/* ------------------------------------------------------------------ FMI 2.0: FMU state */
static void save(const instance *c, saved_state *s) {
    *s = c->s;
    memcpy(s->y, c->model.y, sizeof s->y);
    s->h_try = c->model.h_try;
    s->mode = c->model.mode;
    s->sm = c->sm;
}

/* Restore a saved state: the model is rebuilt from the saved parameters, then given the saved state.
   The calling-sequence state goes back with it (a state saved before initialization is not
   initialized; one saved after an error keeps that error; a master that rolls back after an
   fmi2Discard can step again). */
static void restore(instance *c, const saved_state *s) {
    int i;
    c->s = *s;
    for (i = 0; i < AIRSUSP_N_OUTPUT_NAMES; i++) /* an output without a range is never out of it */
        if (!AIRSUSP_OUTPUT_RANGED[i]) c->s.out_of_range[i] = 0;
    c->sm = s->sm;
    c->out_valid = 0;
    if (c->s.initialized) {
        init_model(c, &c->model);
        memcpy(c->model.y, s->y, sizeof s->y);
        c->model.h_try = s->h_try;
        c->model.mode = s->mode;
    }
}

fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    fmu_state *st;
    BEGIN(GetFMUstate);
    REQUIRE(state, GetFMUstate, FMI2MSG_NULL_STATE);
    st = (fmu_state *)*state;
    if (st && st->magic != STATE_MAGIC) return refuse(c, FMI2MSG_NOT_A_STATE_TO_OVERWRITE);
    if (!st) st = (fmu_state *)calloc(1, sizeof *st);
    if (!st) return refuse(c, FMI2MSG_OUT_OF_MEMORY, "fmi2GetFMUstate");
    st->magic = STATE_MAGIC;
    save(c, &st->s);
    *state = st;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

/* the state behind a host's FMUstate, or NULL when it is not one of this FMU (NULL, freed, garbage) */
static fmu_state *own_state(fmi2FMUstate state) {
    fmu_state *st = (fmu_state *)state;
    return st && st->magic == STATE_MAGIC ? st : NULL;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    const fmu_state *st = own_state(state);
    BEGIN(SetFMUstate);
    if (!st) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2SetFMUstate");
    restore(c, &st->s);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    fmu_state *st;
    BEGIN(FreeFMUstate);
    if (!state || !*state) return finish(c, FMI2SM_CALL_OTHER, fmi2OK); /* the standard: a NULL state is ignored */
    st = own_state(*state);
    if (!st) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2FreeFMUstate");
    st->magic = 0;
    free(st);
    *state = NULL;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

/* the hash of this FMU's GUID, which a serialized state carries */
static uint64_t guid_hash(void) { return airsusp_guid_hash(AIRSUSP_GUID); }

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    BEGIN(SerializedFMUstateSize);
    if (!own_state(state)) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2SerializedFMUstateSize");
    REQUIRE(size, SerializedFMUstateSize, FMI2MSG_NULL_SIZE);
    *size = sizeof(airsusp_serial_header) + sizeof(saved_state);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte bytes[], size_t size) {
    const fmu_state *st = own_state(state);
    airsusp_serial_header hd;
    const size_t need = sizeof hd + sizeof(saved_state);
    BEGIN(SerializeFMUstate);
    if (!st) return refuse(c, FMI2MSG_NOT_A_STATE, "fmi2SerializeFMUstate");
    REQUIRE(bytes, SerializeFMUstate, FMI2MSG_NULL_BYTES);
    if (size < need) return refuse(c, FMI2MSG_SHORT_BUFFER, (unsigned long)size, (unsigned long)need);
    hd = airsusp_serial_header_of(st->s.sm, st->s.time, st->s.time, guid_hash(), &st->s, sizeof st->s);
    memcpy(bytes, &hd, sizeof hd);
    memcpy(bytes + sizeof hd, &st->s, sizeof st->s);
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte bytes[], size_t size,
                                   fmi2FMUstate *state) {
    airsusp_serial_header hd;
    fmu_state *st;
    const char *problem;
    BEGIN(DeSerializeFMUstate);
    REQUIRE(state, DeSerializeFMUstate, FMI2MSG_NULL_STATE);
    problem = airsusp_serial_problem(bytes, size, guid_hash(), &hd);
    if (!problem && hd.size != sizeof(saved_state)) problem = "a state of another version of this FMU";
    if (problem) return refuse(c, FMI2MSG_NOT_SERIALIZED, (unsigned long)size, problem);
    st = (fmu_state *)calloc(1, sizeof *st);
    if (!st) return refuse(c, FMI2MSG_OUT_OF_MEMORY, "fmi2DeSerializeFMUstate");
    st->magic = STATE_MAGIC;
    memcpy(&st->s, bytes + sizeof hd, sizeof st->s);
    *state = st;
    return finish(c, FMI2SM_CALL_OTHER, fmi2OK);
}
