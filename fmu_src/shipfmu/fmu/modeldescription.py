"""Render the curated FMI 2.0 modelDescription.xml from the variable table.

Deterministic: the GUID is a UUID-5 of the interface, and there is no generation date, so the
committed `modeldescription/modelDescription.xml` can be checked against a fresh rendering.
"""
from __future__ import annotations

import json
import re
import uuid
from typing import Optional
from xml.sax.saxutils import quoteattr

from .. import MODEL_IDENTIFIER, __version__
from .variables import ENUMERATIONS, UNITS, VARIABLES, Var

#: the categories the FMU logs in (pythonfmu passes a message only if its category is one the
#: host asked for, so no catch-all category is offered)
LOG_CATEGORIES = {
    "logStatusWarning": "Validity warnings (fmi2Warning status): reverse rpm, low speed, large roll, saturated rpm.",
    "logStatusError": "Refusals (fmi2Error status): bad inputs, parameters, calls and FMU states, and rejected steps.",
}
CAPABILITIES = {
    "needsExecutionTool": "true",  # a Python runtime must be available in the host process
    "canHandleVariableCommunicationStepSize": "true",
    "canInterpolateInputs": "false",
    "maxOutputDerivativeOrder": "0",
    "canRunAsynchronuously": "false",
    "canBeInstantiatedOnlyOncePerProcess": "false",
    "canNotUseMemoryManagementFunctions": "true",
    "canGetAndSetFMUstate": "true",
    "canSerializeFMUstate": "true",
    "providesDirectionalDerivative": "false",
}
DEFAULT_EXPERIMENT = {"startTime": 0.0, "stopTime": 1200.0, "stepSize": 0.1}
MODEL_NAME = "Ship"  # libcosim finds {modelName}_OspModelDescription.xml beside the FMU
DESCRIPTION = ("SR-108 container ship, 4-DOF (surge, sway, yaw, roll) manoeuvring model: Sohn & Kim's "
               "roll coupling on Son & Nomoto's data, with steering gear and shaft dynamics")


def _num(x) -> str:
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    return repr(float(x))


def guid() -> str:
    """UUID-5 of the interface, so it changes whenever a variable does."""
    payload = json.dumps([MODEL_IDENTIFIER, __version__, [v.__dict__ for v in VARIABLES], CAPABILITIES],
                         sort_keys=True, default=str)
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "urn:shipfmu:" + payload)) + "}"


def _scalar(v: Var, vr: int) -> str:
    attrs = [("name", v.name), ("valueReference", str(vr)), ("description", v.description),
             ("causality", v.causality), ("variability", v.fmi_variability)]
    head = " ".join(f"{k}={quoteattr(val)}" for k, val in attrs)
    tattrs = []
    if v.declared_type:
        tattrs.append(("declaredType", v.declared_type))
    for k, val in (("unit", v.unit), ("displayUnit", v.display_unit)):
        if val:
            tattrs.append((k, val))
    for k, val in (("min", v.min), ("max", v.max)):
        if val is not None:
            tattrs.append((k, _num(val)))
    if v.causality != "output":
        tattrs.append(("start", _num(v.start)))
    body = " ".join(f"{k}={quoteattr(val)}" for k, val in tattrs)
    return f'    <ScalarVariable {head}>\n      <{v.type}{" " + body if body else ""}/>\n    </ScalarVariable>'


def generation_date() -> str:
    """Now (or SOURCE_DATE_EPOCH, for reproducible builds) as FMI's xs:dateTime, UTC."""
    import os
    import time
    epoch = os.environ.get("SOURCE_DATE_EPOCH", "")
    t = int(epoch) if epoch.isdigit() else time.time()
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t))


def stamp(xml: str, when: Optional[str] = None) -> str:
    """The XML of a built FMU: `xml` with generationDateAndTime (the curated file has none, so that it
    is the same text for every build)."""
    out, n = re.subn(r'(generationTool="[^"]*")', rf'\1 generationDateAndTime="{when or generation_date()}"', xml,
                     count=1)
    if n != 1:
        raise ValueError("no generationTool attribute to stamp after")
    return out


def unstamp(xml: str) -> str:
    """`xml` without its generationDateAndTime (to compare a built FMU's XML with the curated one)."""
    return re.sub(r' generationDateAndTime="[^"]*"', "", xml, count=1)


def unit_definitions() -> list:
    """The UnitDefinitions element's lines from the variable table's UNITS (the same in FMI 2.0 and 3.0)."""
    L = ["  <UnitDefinitions>"]
    for name, (base, factor, displays) in UNITS.items():
        battrs = " ".join(f'{k}="{e}"' for k, e in base.items())
        if factor != 1.0:
            battrs += f' factor="{_num(factor)}"'
        L.append(f"    <Unit name={quoteattr(name)}>")
        L.append(f"      <BaseUnit {battrs}/>")
        for dname, (dfac, doff) in displays.items():
            off = f' offset="{_num(doff)}"' if doff else ""
            L.append(f'      <DisplayUnit name={quoteattr(dname)} factor="{_num(dfac)}"{off}/>')
        L.append("    </Unit>")
    L.append("  </UnitDefinitions>")
    return L


def render() -> str:
    """The modelDescription.xml text."""
    L = ['<?xml version="1.0" encoding="UTF-8"?>']
    root = {"fmiVersion": "2.0", "modelName": MODEL_NAME, "guid": guid(), "description": DESCRIPTION,
            "author": "shipfmu developers", "version": __version__, "license": "MIT",
            "generationTool": f"shipfmu {__version__} (pythonfmu runtime)",
            "variableNamingConvention": "flat", "numberOfEventIndicators": "0"}
    L.append("<fmiModelDescription " + " ".join(f"{k}={quoteattr(v)}" for k, v in root.items()) + ">")
    caps = {"modelIdentifier": MODEL_IDENTIFIER, **CAPABILITIES}
    L.append("  <CoSimulation " + " ".join(f"{k}={quoteattr(v)}" for k, v in caps.items()) + "/>")
    L += unit_definitions()
    used = [t for t in ENUMERATIONS if any(v.declared_type == t for v in VARIABLES)]
    if used:
        L.append("  <TypeDefinitions>")
        for tname in used:
            L.append(f"    <SimpleType name={quoteattr(tname)}>")
            L.append("      <Enumeration>")
            for value, (iname, idesc) in ENUMERATIONS[tname].items():
                L.append(f'        <Item name={quoteattr(iname)} value="{value}" description={quoteattr(idesc)}/>')
            L.append("      </Enumeration>")
            L.append("    </SimpleType>")
        L.append("  </TypeDefinitions>")
    L.append("  <LogCategories>")
    for cname, cdesc in LOG_CATEGORIES.items():
        L.append(f"    <Category name={quoteattr(cname)} description={quoteattr(cdesc)}/>")
    L.append("  </LogCategories>")
    L.append("  <DefaultExperiment " + " ".join(f'{k}="{_num(v)}"' for k, v in DEFAULT_EXPERIMENT.items()) + "/>")
    L.append("  <ModelVariables>")
    for i, v in enumerate(VARIABLES):
        L.append(f"    <!-- index {i + 1} -->")
        L.append(_scalar(v, i))
    L.append("  </ModelVariables>")
    L.append("  <ModelStructure>")
    outs = [i + 1 for i, v in enumerate(VARIABLES) if v.causality == "output"]
    L.append("    <Outputs>")
    # every output is a function of the state only: no direct feedthrough from the inputs
    L.extend(f'      <Unknown index="{i}" dependencies=""/>' for i in outs)
    L.append("    </Outputs>")
    L.append("    <InitialUnknowns>")
    # at initialisation the outputs depend on the parameters and inputs (steady speed from rpm, ...)
    L.extend(f'      <Unknown index="{i}"/>' for i in outs)
    L.append("    </InitialUnknowns>")
    L.append("  </ModelStructure>")
    L.append("</fmiModelDescription>")
    return "\n".join(L) + "\n"


def terminals_xml() -> str:
    """terminalsAndIcons/terminalsAndIcons.xml (FMI 2.0.4 allows it in an FMI 2.0 FMU, in the FMI 3.0 format,
    whose schema asks fmiVersion 3.x): the terminals of shipfmu.fmu.variables.TERMINALS, each a bus of signals
    matched by member name."""
    from .variables import BY_NAME, TERMINALS
    L = ['<?xml version="1.0" encoding="UTF-8"?>', '<fmiTerminalsAndIcons fmiVersion="3.0">', "  <Terminals>"]
    for name, description, members in TERMINALS:
        caus = {BY_NAME[m].causality for m in members}
        L.append(f'    <Terminal name="{name}" matchingRule="bus" '
                 f'description={quoteattr(description + " (" + "/".join(sorted(caus)) + "s)")}>')
        L.extend(f'      <TerminalMemberVariable variableName="{m}" memberName="{m}" variableKind="signal"/>'
                 for m in members)
        L.append("    </Terminal>")
    L += ["  </Terminals>", "</fmiTerminalsAndIcons>"]
    return "\n".join(L) + "\n"
