//! Every malformed document is refused with one line naming the field and the reason; the
//! examples beside the crate are accepted.

use armbench_codegen::{Form, Input, parse};

/// A valid document with `edit` applied to its JSON value.
fn doc(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v = serde_json::json!({
        "schema": "armbench-controller/v1",
        "sample_time_s": 0.0005,
        "input": "y",
        "state_space": {"a": [[0.5, 0.1], [0.0, 0.2]], "b": [1.0, 2.0], "c": [3.0, 4.0], "d": 5.0},
    });
    edit(&mut v);
    v.to_string()
}

fn tf(num: serde_json::Value, den: serde_json::Value) -> String {
    doc(|v| {
        v.as_object_mut().unwrap().remove("state_space");
        v["transfer_function"] = serde_json::json!({"num": num, "den": den});
    })
}

/// `text` is refused with exactly `expected` (one line).
#[track_caller]
fn refused(text: &str, expected: &str) {
    let error = parse(text).expect_err(text).to_string();
    assert_eq!(error, expected, "for {text}");
    assert_eq!(error.lines().count(), 1);
}

#[test]
fn the_base_document_is_valid() {
    let k = parse(&doc(|_| {})).unwrap();
    assert_eq!((k.order(), k.input, k.form, k.output_limits_nm), (2, Input::Y, Form::StateSpace, None));
    assert_eq!(k.a(0, 1), 0.1);
}

#[test]
fn the_examples_are_valid() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/examples");
    let ss = parse(&std::fs::read_to_string(format!("{dir}/example-pid-state-space.json")).unwrap()).unwrap();
    assert_eq!((ss.order(), ss.input, ss.form), (3, Input::Error, Form::StateSpace));
    let tf = parse(&std::fs::read_to_string(format!("{dir}/example-pid-transfer-function.json")).unwrap()).unwrap();
    assert_eq!((tf.order(), tf.input, tf.form, tf.output_limits_nm), (2, Input::Error, Form::TransferFunction, Some((-20.0, 20.0))));
}

#[test]
fn the_document_itself() {
    refused("[1, 2]", "(document): invalid type: sequence, expected an armbench-controller/v1 document (a JSON object)");
    refused("{\"schema\": ", "(document) line 1, column 11: not valid JSON: EOF while parsing a value");
    refused(
        "{\"schema\": \"armbench-controller/v1\",\n \"d\": NaN}",
        "(document) line 2, column 7: not a finite number: NaN and Infinity are not JSON, and every coefficient must be finite (Python: json.dump(..., allow_nan=False) catches them)",
    );
    refused(
        "{\"x\": -Infinity}",
        "(document) line 1, column 8: not a finite number: NaN and Infinity are not JSON, and every coefficient must be finite (Python: json.dump(..., allow_nan=False) catches them)",
    );
    refused("{\"x\": 1e400}", "(document) line 1, column 11: not a finite number: beyond the range of f64");
    refused(
        &doc(|v| v["gain"] = 1.into()),
        "gain: unknown field `gain`, expected one of `schema`, `sample_time_s`, `input`, `state_space`, `transfer_function`, `output_limits_nm`, `anti_windup_gain`",
    );
    refused(
        &doc(|v| {
            v.as_object_mut().unwrap().remove("state_space");
        }),
        "(document): missing the controller: give state_space {a, b, c, d} or transfer_function {num, den}",
    );
    refused(
        &doc(|v| v["transfer_function"] = serde_json::json!({"num": [1.0], "den": [1.0]})),
        "state_space: give either state_space or transfer_function, not both",
    );
}

#[test]
fn schema_sample_time_and_input() {
    refused(&doc(|v| { v.as_object_mut().unwrap().remove("schema"); }), "schema: missing");
    refused(
        &doc(|v| v["schema"] = "armbench-controller/v2".into()),
        "schema: unsupported \"armbench-controller/v2\" (this armbench reads \"armbench-controller/v1\")",
    );
    // Another version is named as such, not as a v1 document missing its fields.
    refused(
        r#"{"schema": "armbench-controller/v2", "plant": {}}"#,
        "schema: unsupported \"armbench-controller/v2\" (this armbench reads \"armbench-controller/v1\")",
    );
    refused(
        &doc(|v| v["sample_time_s"] = 0.001.into()),
        "sample_time_s: must be 0.0005 (the benchmark samples every 0.5 ms), found 0.001: discretise the controller at 0.5 ms",
    );
    refused(&doc(|v| v["sample_time_s"] = "0.0005".into()), "sample_time_s: invalid type: string \"0.0005\", expected f64");
    // Float noise of a computed sample time is tolerated.
    parse(&doc(|v| v["sample_time_s"] = (1.0 / 2000.0 + 1e-19).into())).unwrap();
    refused(&doc(|v| { v.as_object_mut().unwrap().remove("input"); }), "input: missing");
    refused(
        &doc(|v| v["input"] = "e".into()),
        "input: unknown variant `e`, expected `y` or `error`",
    );
}

#[test]
fn state_space_shapes_and_numbers() {
    refused(&doc(|v| v["state_space"] = 3.into()), "state_space: invalid type: integer `3`, expected an object {a, b, c, d}");
    refused(&doc(|v| v["state_space"]["e"] = 3.into()), "state_space.e: unknown field `e`, expected one of `a`, `b`, `c`, `d`");
    refused(&doc(|v| { v["state_space"].as_object_mut().unwrap().remove("c"); }), "state_space.c: missing");
    refused(
        &doc(|v| v["state_space"]["a"] = serde_json::json!([[0.5, 0.1], [0.0]])),
        "state_space.a: not square: 2 rows, but row 1 has 1 entry",
    );
    refused(
        &doc(|v| v["state_space"]["a"] = serde_json::json!([[0.5, 0.1, 0.0], [0.0, 0.2, 0.0]])),
        "state_space.a: not square: 2 rows, but row 0 has 3 entries",
    );
    refused(&doc(|v| v["state_space"]["a"] = serde_json::json!([0.5, 0.1])), "state_space.a[0]: invalid type: floating point `0.5`, expected a sequence");
    refused(
        &doc(|v| v["state_space"]["b"] = serde_json::json!([1.0, 2.0, 3.0])),
        "state_space.b: 3 entries, but a is 2×2: b needs one entry per state",
    );
    refused(
        &doc(|v| v["state_space"]["c"] = serde_json::json!([1.0])),
        "state_space.c: 1 entry, but a is 2×2: c needs one entry per state",
    );
    refused(
        &doc(|v| v["state_space"]["b"] = serde_json::json!([[1.0], [2.0]])),
        "state_space.b[0]: invalid type: sequence, expected f64 (this is a flat list: flatten a column or row matrix, e.g. B.flatten().tolist())",
    );
    refused(
        &doc(|v| v["state_space"]["d"] = serde_json::json!([[5.0]])),
        "state_space.d: invalid type: sequence, expected f64 (the controller is single-input single-output: write D[0][0] as a number)",
    );
    refused(&doc(|v| v["state_space"]["a"][1][0] = serde_json::Value::Null), "state_space.a[1][0]: invalid type: null, expected f64");
    refused(&doc(|v| v["state_space"]["c"][1] = true.into()), "state_space.c[1]: invalid type: boolean `true`, expected f64");
    let big = vec![vec![0.0; 65]; 65];
    refused(
        &doc(|v| v["state_space"]["a"] = serde_json::json!(big)),
        "state_space.a: 65 states, more than the 64 this armbench builds (reduce the order, e.g. by balanced truncation)",
    );
    // A static gain: no state at all.
    let gain = parse(&doc(|v| v["state_space"] = serde_json::json!({"a": [], "b": [], "c": [], "d": -12.0}))).unwrap();
    assert_eq!(gain.order(), 0);
}

#[test]
fn transfer_functions() {
    use serde_json::json;
    refused(&tf(json!([]), json!([1.0])), "transfer_function.num: empty (give at least one coefficient; [0] is the zero controller)");
    refused(&tf(json!([1.0]), json!([])), "transfer_function.den: empty (give at least den[0], the coefficient of z^0)");
    refused(&tf(json!([1.0]), json!([0.0, 0.0])), "transfer_function.den: every coefficient is zero");
    refused(
        &tf(json!([1.0, 0.5]), json!([0.0, 1.0])),
        "transfer_function: improper (not causal): num starts at z^-0 but den at z^-1, so the output would need future inputs",
    );
    refused(
        &tf(json!([0.0, 1.0]), json!([0.0, 1.0, 0.5])),
        "transfer_function.den[0]: must be non-zero (it normalises the system); num and den share the factor z^-1: drop their first 1 coefficients",
    );
    refused(&tf(json!([1.0, "x"]), json!([1.0])), "transfer_function.num[1]: invalid type: string \"x\", expected f64");
    refused(
        &doc(|v| {
            v.as_object_mut().unwrap().remove("state_space");
            v["transfer_function"] = json!({"num": [1.0], "den": [1.0], "dt": 0.0005});
        }),
        "transfer_function.dt: unknown field `dt`, expected `num` or `den`",
    );
    let mut long = vec![0.0; 66];
    long[0] = 1.0;
    long[65] = 0.1;
    refused(&tf(json!([1.0]), json!(long)), "transfer_function: order 65, more than the 64 this armbench builds");
    // Trailing zeros do not count towards the order.
    long[65] = 0.0;
    assert_eq!(parse(&tf(json!([1.0, 0.0]), json!(long))).unwrap().order(), 0);
}

#[test]
fn output_limits() {
    refused(&doc(|v| v["output_limits_nm"] = serde_json::json!([5.0])), "output_limits_nm: expected [lo, hi], found 1 number");
    refused(&doc(|v| v["output_limits_nm"] = serde_json::json!([5.0, -5.0])), "output_limits_nm: lo must be below hi, found [5, -5]");
    refused(&doc(|v| v["output_limits_nm"] = serde_json::json!({"lo": -5.0})), "output_limits_nm: invalid type: map, expected a sequence");
    let k = parse(&doc(|v| v["output_limits_nm"] = serde_json::json!([-5, 5.5]))).unwrap();
    assert_eq!(k.output_limits_nm, Some((-5.0, 5.5)));
}

#[test]
fn an_anti_windup_gain_needs_the_clamp_and_one_finite_gain_per_state() {
    refused(
        &doc(|v| v["anti_windup_gain"] = serde_json::json!([0.2, 0.4])),
        "anti_windup_gain: needs output_limits_nm: the anti-windup tells the state the clamped output, and there is no clamp",
    );
    let limited = |gain: serde_json::Value| {
        doc(move |v| {
            v["output_limits_nm"] = serde_json::json!([-5.0, 5.0]);
            v["anti_windup_gain"] = gain;
        })
    };
    refused(&limited(serde_json::json!([0.2])), "anti_windup_gain: 1 entry, but the controller has 2 states: one gain per state");
    refused(&limited(serde_json::json!([0.2, "x"])), "anti_windup_gain[1]: invalid type: string \"x\", expected f64");
    refused(&limited(serde_json::json!(0.2)), "anti_windup_gain: invalid type: floating point `0.2`, expected a sequence");
    let k = parse(&limited(serde_json::json!([0.2, 0.4]))).unwrap();
    assert_eq!(k.anti_windup_gain, Some(vec![0.2, 0.4]));
    assert_eq!(parse(&doc(|_| {})).unwrap().anti_windup_gain, None, "optional: old documents have none");

    let tf_limited = doc(|v| {
        v.as_object_mut().unwrap().remove("state_space");
        v["transfer_function"] = serde_json::json!({"num": [1.0, 0.5], "den": [1.0, -1.0]});
        v["output_limits_nm"] = serde_json::json!([-5.0, 5.0]);
        v["anti_windup_gain"] = serde_json::json!([0.1, 0.2]);
    });
    refused(
        &tf_limited,
        "anti_windup_gain: 2 entries, but the controller has 1 state (of the transfer function's realisation, one per order): one gain per state",
    );
}

/// Where serde's derived structs are lenient, the reader is not: an object is only an object
/// (never an array read field by field) and an optional field, once given, is not `null`; the
/// schema says the same.
#[test]
fn sections_are_objects_and_optional_fields_are_not_null() {
    refused(
        &doc(|v| v["state_space"] = serde_json::json!([[[0.5]], [1.0], [3.0], 5.0])),
        "state_space: invalid type: sequence, expected an object {a, b, c, d}",
    );
    refused(
        r#"["armbench-controller/v1", 0.0005, "y", {"a": [], "b": [], "c": [], "d": 1.0}]"#,
        "(document): invalid type: sequence, expected an armbench-controller/v1 document (a JSON object)",
    );
    refused(&doc(|v| v["output_limits_nm"] = serde_json::Value::Null), "output_limits_nm: invalid type: null, expected a sequence");
    refused(
        &doc(|v| v["transfer_function"] = serde_json::Value::Null),
        "transfer_function: invalid type: null, expected an object {num, den}",
    );
}

/// The path names the element however deep it is, in a transfer function's lists and in a
/// state space's rows alike.
#[test]
fn an_error_names_the_path_of_the_field() {
    let a: Vec<Vec<serde_json::Value>> = (0..4).map(|i| (0..4).map(|j| serde_json::json!(0.1 * (i + j) as f64)).collect()).collect();
    let doc4 = doc(|v| {
        v["state_space"] = serde_json::json!({"a": a, "b": [1.0, 2.0, 3.0, 4.0], "c": [1.0, 0.0, 0.0, 0.0], "d": 0.0});
        v["state_space"]["a"][3][1] = "x".into();
    });
    refused(&doc4, "state_space.a[3][1]: invalid type: string \"x\", expected f64");
    refused(&tf(serde_json::json!([1.0]), serde_json::json!([1.0, -0.5, {}])), "transfer_function.den[2]: invalid type: map, expected f64");
}

/// A value quoted back is cut, so that one bad field cannot make a long line.
#[test]
fn a_quoted_value_is_bounded() {
    let long = "x".repeat(100_000);
    let error = parse(&doc(|v| v["sample_time_s"] = long.clone().into())).unwrap_err();
    assert_eq!(error.field, "sample_time_s");
    assert!(error.reason.starts_with("invalid type: string \"xxx"), "{}", error.reason);
    assert_eq!(error.reason.chars().count(), armbench_codegen::SpecError::MAX_REASON_CHARS + 1);
    assert!(error.reason.ends_with('…'));
    let key_error = parse(&doc(|v| v[long.as_str()] = 1.into())).unwrap_err();
    assert!(key_error.to_string().chars().count() < 700, "{}", key_error.to_string().len());
}
