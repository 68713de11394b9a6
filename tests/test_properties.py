"""Property tests: documents generated from the scenario and study schemas are either accepted or
rejected with fessim's own one-line error naming a field of the document (hypothesis, 500 each)."""

import datetime
import re
import types
import typing

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from fessim.config.scenario import Scenario, ScenarioError, build_scenario
from fessim.controllers.presets import PRESETS
from fessim.controllers.rowing_presets import ROWING_PRESETS
from fessim.execution.study import study_runs

# derandomize: the same 500 documents every CI run, so a failure reproduces; set it False locally to explore
EXAMPLES = settings(max_examples=500, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.too_slow])
FIELD_NAMED = re.compile(r"^(?:study run .*? / seed \d+: )?(?:scenario|study|cluster) field '(.+?)': \S")

# Anything a TOML document can hold that is no valid value: wrong types, dates, non-finite numbers.
junk = st.one_of(
    st.booleans(), st.text(max_size=8), st.integers(min_value=-2 ** 63, max_value=2 ** 63 - 1),
    st.floats(allow_nan=True, allow_infinity=True), st.dates(), st.times(),
    st.datetimes(min_value=datetime.datetime(1900, 1, 1)),
    st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))
# Controller names stay within presets and made-up ones: a random 'module:Class' would import anything.
controller_names = st.sampled_from([*PRESETS, *ROWING_PRESETS, "nope", "no_such_module:Thing"])


def value_of(annotation, name: str = "") -> st.SearchStrategy:
    """Mostly well-typed values of a field's annotation (any magnitude), sometimes junk."""
    if name == "name":
        return controller_names
    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        typed = document_of(annotation)
    elif origin is typing.Literal:
        typed = st.sampled_from(args)
    elif origin in (typing.Union, types.UnionType):
        typed = st.one_of([value_of(a, name) for a in args if a is not type(None)])
    elif origin is dict:
        typed = st.dictionaries(st.sampled_from(["RQ", "RH", "RG", "Q", "kp", "ki", "x"]), value_of(args[1]),
                                max_size=3)
    elif origin is tuple:
        inner = value_of(args[0])
        typed = st.lists(inner, max_size=3) if len(args) == 2 and args[1] is Ellipsis else \
            st.lists(inner, min_size=len(args), max_size=len(args))
    elif annotation is bool:
        typed = st.booleans()
    elif annotation is int:
        typed = st.integers(min_value=-10, max_value=10 ** 6)
    elif annotation is float:
        typed = st.floats(min_value=-1e6, max_value=1e6) | st.sampled_from([0.0, 0.02, 1e-4, 30.0])
    elif annotation is str:
        typed = st.text(max_size=10)
    else:
        typed = junk
    return st.one_of(typed, typed, typed, junk)


def document_of(model: type[BaseModel]) -> st.SearchStrategy:
    """A table with any subset of the model's fields, now and then an unknown key."""
    optional = {name: value_of(field.annotation, name) for name, field in model.model_fields.items()}
    return st.fixed_dictionaries({}, optional={**optional, "unknown_key": junk})


def assert_accepted_or_named(call, document: dict, check_accepted) -> None:
    """call() either returns what check_accepted(document, result) finds faithful to the document, or
    raises a one-line ScenarioError naming one of its fields."""
    try:
        result = call()
    except ScenarioError as error:
        message = str(error)
        assert "\n" not in message and len(message) < 1000, message
        named = FIELD_NAMED.match(message)
        assert named, f"names no field: {message}"
        assert named.group(1).split(".")[0] in {*Scenario.model_fields, "base", "grid", "name", *keys(document)}, message
    else:
        check_accepted(document, result)


def assert_holds(given, held, where: str = "") -> None:
    """Every value of the document is the one the model holds (a list as a tuple, an int as a float)."""
    if isinstance(given, dict):
        assert isinstance(held, dict), where
        for key, value in given.items():
            assert key in held, f"{where}.{key} is not held"
            assert_holds(value, held[key], f"{where}.{key}")
    elif isinstance(given, list):
        assert isinstance(held, tuple) and len(held) == len(given), where
        for i, (value, kept) in enumerate(zip(given, held)):
            assert_holds(value, kept, f"{where}[{i}]")
    else:
        assert held == given and type(held) in (type(given), float), f"{where}: {given!r} held as {held!r}"


def keys(node) -> set[str]:
    """Every key of a document, at any depth, as an error message writes it."""
    if isinstance(node, dict):
        return {str(k) or '""' for k in node} | {k for v in node.values() for k in keys(v)}
    if isinstance(node, list):
        return {k for v in node for k in keys(v)}
    return set()


@EXAMPLES
@given(document_of(Scenario))
def test_scenario_documents_are_accepted_or_rejected_naming_the_field(document):
    assert_accepted_or_named(lambda: build_scenario(document), document, scenario_holds)


def scenario_holds(document: dict, scenario) -> None:
    """The scenario holds every value of the document; a [stimulation] table that restates the defaults
    is held as none at all (the same run, the same hash)."""
    if "stimulation" in document and scenario.stimulation is None:
        document = {key: value for key, value in document.items() if key != "stimulation"}
        assert build_scenario(document).digest() == scenario.digest()
    assert_holds(document, scenario.model_dump())


def in_range(field) -> st.SearchStrategy:
    """Values a bool, Literal or float field accepts: a float within its Field bounds."""
    if typing.get_origin(field.annotation) is typing.Literal:
        return st.sampled_from(typing.get_args(field.annotation))
    if field.annotation is bool:
        return st.booleans()
    assert field.annotation is float, field
    bounds = {"min_value": None, "max_value": None, "exclude_min": False, "exclude_max": False}
    for limit in field.metadata:
        for name, key, exclude in (("ge", "min_value", None), ("gt", "min_value", "exclude_min"),
                                   ("le", "max_value", None), ("lt", "max_value", "exclude_max")):
            if hasattr(limit, name):
                bounds[key] = getattr(limit, name)
                if exclude:
                    bounds[exclude] = True
    return st.floats(allow_nan=False, allow_infinity=False, **bounds)


def valid_document_of(model: type[BaseModel]) -> st.SearchStrategy:
    return st.fixed_dictionaries({}, optional={name: in_range(field) for name, field in model.model_fields.items()})


environment = Scenario.model_fields["environment"].annotation
valid_scenarios = st.fixed_dictionaries({}, optional={
    "duration_s": st.floats(min_value=0.02, max_value=86400.0),  # one control period to 24 h
    "seed": st.integers(min_value=0, max_value=2 ** 63 - 1),
    "controller": st.fixed_dictionaries({"name": st.sampled_from(sorted(PRESETS))}),
    "environment": st.fixed_dictionaries({}, optional={
        name: valid_document_of(field.annotation) for name, field in environment.model_fields.items()}),
    "subject": st.fixed_dictionaries({"height_m": in_range(Scenario.model_fields["subject"].annotation.model_fields[
        "height_m"])}),
})


@EXAMPLES
@given(valid_scenarios)
def test_valid_scenario_documents_are_accepted_holding_their_values(document):
    try:
        scenario = build_scenario(document)
    except ScenarioError as error:  # values in range, but an entry its table's switch leaves without effect
        assert "has no effect here" in str(error), error
        return
    assert_holds(document, scenario.model_dump())


grid = st.fixed_dictionaries({}, optional={
    "controllers": st.lists(controller_names | st.fixed_dictionaries({"name": controller_names}) | junk, max_size=3),
    "environments": st.dictionaries(st.text(max_size=4), document_of(Scenario.model_fields["environment"].annotation)
                                    | junk, max_size=2),
    "subjects": st.dictionaries(st.text(max_size=4), st.fixed_dictionaries({}, optional={"height_m": st.floats()})
                                | junk, max_size=2),
    "seeds": st.lists(st.integers(min_value=-5, max_value=5) | junk, max_size=2),
    "unknown_key": junk,
})
studies = st.fixed_dictionaries({}, optional={
    "name": st.text(max_size=5) | junk,
    "base": st.fixed_dictionaries({"duration_s": st.just(0.1)}, optional={"exercise": st.sampled_from(["cycling", "rowing"])})
    | junk,
    "grid": st.lists(grid | junk, max_size=2) | grid | junk,
})


@EXAMPLES
@given(studies)
def test_study_documents_are_accepted_or_rejected_naming_the_field(document):
    assert_accepted_or_named(lambda: study_runs(document), document, study_holds_its_base)


def study_holds_its_base(document: dict, runs) -> None:
    """Every run has the base's duration and exercise (a grid changes neither; without a base, the
    standard cycling scenario's 30 s) and its seed."""
    base = document.get("base", {})
    for run in runs:
        assert run.scenario.duration_s == base.get("duration_s", 30.0)
        assert run.scenario.exercise == base.get("exercise", "cycling")
        assert run.scenario.seed == run.seed
