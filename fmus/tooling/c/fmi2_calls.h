/* The FMI 2.0 calls of dobsim's entry library (loader.c), as X-macro tables of
 * X(name, (parameters), (arguments)):
 *
 *   DOBSIM_INSTANTIATIONS  the instantiation, which loads first (loader.c defines it by hand);
 *   DOBSIM_FORWARDED       every other call pythonfmu's binary exports: forwarded as they are,
 *                          fmi2Error on a NULL instance;
 *   DOBSIM_FORWARDED_OWN   forwarded calls that loader.c defines by hand: the calls of the one-
 *                          crossing fast path (get/set Real, doStep, reset, lastSuccessfulTime, terminated).
 *
 * The FMI 3.0 tables are read from the standard's fmi3FunctionTypes.h at build time and written
 * into the generated dobsim_fmu_config.h; this one is fixed (fmi2FunctionTypes.h leaves some
 * parameters unnamed), the common and co-simulation calls of fmi2FunctionTypes.h. */
#ifndef DOBSIM_FMI2_CALLS_H
#define DOBSIM_FMI2_CALLS_H

#define DOBSIM_INSTANTIATIONS(X) \
    X(fmi2Instantiate, (fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID, \
                        fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions, \
                        fmi2Boolean visible, fmi2Boolean loggingOn), \
      (instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn))

#define DOBSIM_FORWARDED(X) \
    X(fmi2SetDebugLogging, (fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, \
                            const fmi2String categories[]), \
      (c, loggingOn, nCategories, categories)) \
    X(fmi2SetupExperiment, (fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, \
                            fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime), \
      (c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime)) \
    X(fmi2EnterInitializationMode, (fmi2Component c), (c)) \
    X(fmi2ExitInitializationMode, (fmi2Component c), (c)) \
    X(fmi2Terminate, (fmi2Component c), (c)) \
    X(fmi2GetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]), \
      (c, vr, nvr, value)) \
    X(fmi2GetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]), \
      (c, vr, nvr, value)) \
    X(fmi2GetString, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]), \
      (c, vr, nvr, value)) \
    X(fmi2SetInteger, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, \
                       const fmi2Integer value[]), \
      (c, vr, nvr, value)) \
    X(fmi2SetBoolean, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, \
                       const fmi2Boolean value[]), \
      (c, vr, nvr, value)) \
    X(fmi2SetString, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, \
                      const fmi2String value[]), \
      (c, vr, nvr, value)) \
    X(fmi2GetFMUstate, (fmi2Component c, fmi2FMUstate *FMUstate), (c, FMUstate)) \
    X(fmi2SetFMUstate, (fmi2Component c, fmi2FMUstate FMUstate), (c, FMUstate)) \
    X(fmi2FreeFMUstate, (fmi2Component c, fmi2FMUstate *FMUstate), (c, FMUstate)) \
    X(fmi2SerializedFMUstateSize, (fmi2Component c, fmi2FMUstate FMUstate, size_t *size), \
      (c, FMUstate, size)) \
    X(fmi2SerializeFMUstate, (fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], \
                              size_t size), \
      (c, FMUstate, serializedState, size)) \
    X(fmi2DeSerializeFMUstate, (fmi2Component c, const fmi2Byte serializedState[], size_t size, \
                                fmi2FMUstate *FMUstate), \
      (c, serializedState, size, FMUstate)) \
    X(fmi2GetDirectionalDerivative, (fmi2Component c, const fmi2ValueReference vUnknown_ref[], \
                                     size_t nUnknown, const fmi2ValueReference vKnown_ref[], \
                                     size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]), \
      (c, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown)) \
    X(fmi2SetRealInputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, \
                                    const fmi2Integer order[], const fmi2Real value[]), \
      (c, vr, nvr, order, value)) \
    X(fmi2GetRealOutputDerivatives, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, \
                                     const fmi2Integer order[], fmi2Real value[]), \
      (c, vr, nvr, order, value)) \
    X(fmi2CancelStep, (fmi2Component c), (c)) \
    X(fmi2GetStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Status *value), (c, s, value)) \
    X(fmi2GetIntegerStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Integer *value), (c, s, value)) \
    X(fmi2GetStringStatus, (fmi2Component c, const fmi2StatusKind s, fmi2String *value), (c, s, value))

#define DOBSIM_FORWARDED_OWN(X) \
    X(fmi2Reset, (fmi2Component c), (c)) \
    X(fmi2GetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]), \
      (c, vr, nvr, value)) \
    X(fmi2SetReal, (fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]), \
      (c, vr, nvr, value)) \
    X(fmi2DoStep, (fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize, \
                   fmi2Boolean noSetFMUStatePriorToCurrentPoint), \
      (c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint)) \
    X(fmi2GetRealStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Real *value), (c, s, value)) \
    X(fmi2GetBooleanStatus, (fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value), (c, s, value))

#endif
