"""The rule ids of ``dobsim check``, each with a one-line explanation (``dobsim check --list-rules``).

A rule id is the stable name of one kind of problem: it is what ``--warn-only`` takes, what the
JSON ``rule`` field, the JUnit failure ``type`` and the GitHub annotation ``title`` carry, and it
does not change when a message is reworded. Every rule a check can report is listed here.
"""

RULES = {
    # inputs
    "path": "a named path does not exist, is neither an .fmu nor an .ssp, or is a folder without any",
    # FMU archive and model description
    "archive": "the FMU is a readable zip with modelDescription.xml at its root, only stored/deflated "
               "entries, no absolute, '..' or backslash paths and no duplicates",
    "archive-limits": "the archive's entries stay within the size and count limits (DOBSIM_MAX_*)",
    "xml": "modelDescription.xml is well-formed XML without a DOCTYPE",
    "fmpy-read": "fmpy can read the model description",
    "xsd": "modelDescription.xml validates against the FMI 2.0 or FMI 3.0 XSD (fmpy's copies)",
    "fmi-version": "the FMU declares fmiVersion=\"2.0\" or \"3.0\" (the versions checked)",
    "fmpy-validate": "fmpy.validation.validate_fmu reports nothing",
    "description": "(house rule, --strict) the model and every variable have a description",
    "units": "every unit a type or variable references is defined in UnitDefinitions",
    "types": "every declaredType is defined in TypeDefinitions",
    "causality-variability": "the causality/variability combination is legal (FMI 2.0 section 2.2.7, "
                             "FMI 3.0 section 2.4.7.4)",
    "causality-variability-initial": "initial is legal for the causality/variability (FMI 2.0 section 2.2.7, "
                                     "FMI 3.0 section 2.4.7.4)",
    "variability-type": "(FMI 3.0) only Float32 and Float64 variables have variability=\"continuous\"",
    "independent": "(FMI 3.0) exactly one variable has causality=\"independent\", a Float32 or Float64",
    "value-references": "(FMI 3.0) every variable has a value reference of its own",
    "dimensions": "(FMI 3.0) every Dimension has a positive start or references a UInt64 structural parameter "
                  "or constant with a positive start, no structural parameter or Clock is an array, and an "
                  "array has one start value or one per element",
    "start": "a start value is present exactly where causality and initial require one",
    "model-structure-outputs": "ModelStructure lists every output once (FMI 2.0: Outputs/Unknown, in order, "
                               "depending on inputs only; FMI 3.0: Output, depending on inputs, states, "
                               "parameters or the independent variable, by existing value references)",
    "model-structure-initial-unknowns": "ModelStructure lists exactly the initial unknowns (FMI 2.0: "
                                        "InitialUnknowns/Unknown, in order; FMI 3.0: InitialUnknown), once each, "
                                        "with legal dependencies",
    "binary": "a binary for this platform named after the modelIdentifier exists and is readable",
    "binary-functions": "the binary exports every FMI 2.0 (or FMI 3.0: common and co-simulation) function",
    "binary-native-host": "(house rule, --strict) a binary that uses the Python C API lists libpython "
                          "as a dependency, so that it loads in a native host",
    # FMU smoke run
    "model-exchange": "(FMI 2.0 Model Exchange) every state derivative is a Real with a derivative attribute "
                      "naming a continuous Real state, listed in ModelStructure/Derivatives; "
                      "numberOfEventIndicators is a whole number",
    "dynamic-status": "every FMI call of the smoke run (instantiate .. doStep .. free) returns fmi2OK / fmi3OK",
    "dynamic-finite": "every Real (FMI 3.0: Float32/Float64) output of the smoke run is finite",
    "dynamic-repeat": "a second instance in the same process reproduces the first run",
    "dynamic-fmu-state": "stepping again after fmi2SetFMUstate / fmi3SetFMUState reproduces the original step",
    "dynamic-crash": "the smoke run does not crash the host process",
    "dynamic-timeout": "the smoke run of one FMU ends within its time limit (--timeout, default 30 s); "
                       "the message names the call that did not return and the simulated time",
    # SSP
    "ssp-archive": "the SSP is a readable zip with SystemStructure.ssd at its root and safe, "
                   "stored/deflated entries",
    "ssp-archive-limits": "the SSP's entries stay within the size and count limits (DOBSIM_MAX_*)",
    "ssp-xml": "the SSD and every .ssv are well-formed XML without a DOCTYPE",
    "ssp-xsd": "the SSD and every .ssv validate against the SSP 1.0 or SSP 2.0 XSDs (by their version)",
    "ssp-component": "every component is an FMU component whose source is a readable FMU in the archive",
    "ssp-connector": "every connector matches its FMU variable (name, causality, type, unit; SSP 2.0: "
                     "array shape)",
    "ssp-connection": "every connection joins existing connectors, from an output to an input",
    "ssp-connection-units": "connected connectors have the same unit or the same SI base-unit exponents",
    "ssp-connection-type": "an output drives an input of its type (Integer/Enumeration may drive Real), "
                           "and no input is driven twice",
    "unsupported-feature": "(a warning: dobsim's limit, not a fault of the file) a valid FMU or SSP uses a "
                           "feature dobsim does not host, which dobsim run refuses by name: FMI 3.0 clocks of "
                           "the kinds it does not host (countdown, tunable, ...; orchestrator/clocks.py), Model "
                           "Exchange only, nested systems, system connectors, connections into parameters",
    "ssp-annotation": "dobsim's org.dobsim.master annotation holds numbers and names this system's components",
    "ssp-parameter-binding": "every parameter binding names an existing, settable variable of matching type",
}
