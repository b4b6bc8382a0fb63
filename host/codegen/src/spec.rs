//! Reading and validating an `armbench-controller/v1` document. Walked by hand from a
//! `serde_json::Value` so that every error names the field's full path (`state_space.a[2][0]`)
//! and says why in words a designer understands.

use serde_json::{Map, Value};

use crate::{Input, LinearController, MAX_ORDER, SAMPLE_TIME_TOLERANCE_S, SCHEMA, SpecError};
use armbench_controller_abi::SAMPLE_TIME_S;

const TOP_FIELDS: &[&str] =
    &["schema", "sample_time_s", "input", "state_space", "transfer_function", "output_limits_nm", "anti_windup_gain"];
const STATE_SPACE_FIELDS: &[&str] = &["a", "b", "c", "d"];
const TRANSFER_FUNCTION_FIELDS: &[&str] = &["num", "den"];

type Result<T> = std::result::Result<T, SpecError>;

/// Reads an `armbench-controller/v1` document: the first problem found, as one line naming the
/// field, or the validated controller.
pub fn parse(json: &str) -> Result<LinearController> {
    let value: Value = serde_json::from_str(json).map_err(|e| syntax_error(json, &e))?;
    let Value::Object(top) = &value else {
        return Err(SpecError::new("(document)", format!("expected a JSON object, found {}", kind(&value))));
    };
    refuse_unknown(top, "", TOP_FIELDS)?;

    let schema = required(top, "", "schema")?;
    match schema.as_str() {
        Some(SCHEMA) => {}
        Some(other) => {
            return Err(SpecError::new("schema", format!("unsupported \"{other}\" (this armbench reads \"{SCHEMA}\")")));
        }
        None => return Err(SpecError::new("schema", format!("expected the string \"{SCHEMA}\", found {}", kind(schema)))),
    }

    let ts = number(required(top, "", "sample_time_s")?, "sample_time_s")?;
    if (ts - SAMPLE_TIME_S).abs() > SAMPLE_TIME_TOLERANCE_S {
        return Err(SpecError::new(
            "sample_time_s",
            format!("must be 0.0005 (the benchmark samples every 0.5 ms), found {ts}: discretise the controller at 0.5 ms"),
        ));
    }

    let input_value = required(top, "", "input")?;
    let input = match input_value.as_str() {
        Some("y") => Input::Y,
        Some("error") => Input::Error,
        Some(other) => {
            return Err(SpecError::new(
                "input",
                format!("unknown \"{other}\" (expected \"y\", the measured angle, or \"error\", e = 0 - y)"),
            ));
        }
        None => {
            return Err(SpecError::new("input", format!("expected \"y\" or \"error\", found {}", kind(input_value))));
        }
    };

    let output_limits_nm = match top.get("output_limits_nm") {
        None => None,
        Some(v) => Some(limits(v)?),
    };

    let controller = match (top.get("state_space"), top.get("transfer_function")) {
        (Some(_), Some(_)) => Err(SpecError::new(
            "state_space",
            "give either state_space or transfer_function, not both",
        )),
        (None, None) => Err(SpecError::new(
            "(document)",
            "missing the controller: give state_space {a, b, c, d} or transfer_function {num, den}",
        )),
        (Some(ss), None) => state_space(ss, input, output_limits_nm),
        (None, Some(tf)) => transfer_function(tf, input, output_limits_nm),
    }?;
    match top.get("anti_windup_gain") {
        None => Ok(controller),
        Some(v) => {
            let gain = anti_windup_gain(v, &controller)?;
            Ok(LinearController { anti_windup_gain: Some(gain), ..controller })
        }
    }
}

/// `L`: one finite number per state, and only with a clamp to tell the state about.
fn anti_windup_gain(value: &Value, controller: &LinearController) -> Result<Vec<f64>> {
    let field = "anti_windup_gain";
    if controller.output_limits_nm.is_none() {
        return Err(SpecError::new(
            field,
            "needs output_limits_nm: the anti-windup tells the state the clamped output, and there is no clamp",
        ));
    }
    let gain = numbers(value, field)?;
    let n = controller.order();
    if gain.len() != n {
        let states = match controller.form {
            crate::Form::StateSpace => "",
            crate::Form::TransferFunction => " (of the transfer function's realisation, one per order)",
        };
        return Err(SpecError::new(
            field,
            format!(
                "{}, but the controller has {}{states}: one gain per state",
                plural(gain.len(), "entry", "entries"),
                plural(n, "state", "states")
            ),
        ));
    }
    Ok(gain)
}

fn state_space(value: &Value, input: Input, output_limits_nm: Option<(f64, f64)>) -> Result<LinearController> {
    let ss = object(value, "state_space")?;
    refuse_unknown(ss, "state_space.", STATE_SPACE_FIELDS)?;

    let a_value = required(ss, "state_space.", "a")?;
    let rows = array(a_value, "state_space.a")?;
    let n = rows.len();
    if n > MAX_ORDER {
        return Err(SpecError::new(
            "state_space.a",
            format!("{n} states, more than the {MAX_ORDER} this armbench builds (reduce the order, e.g. by balanced truncation)"),
        ));
    }
    let mut a = Vec::with_capacity(n * n);
    for (i, row) in rows.iter().enumerate() {
        let field = format!("state_space.a[{i}]");
        let row = array(row, &field)?;
        if row.len() != n {
            return Err(SpecError::new(
                "state_space.a",
                format!("not square: {n} rows, but row {i} has {}", plural(row.len(), "entry", "entries")),
            ));
        }
        for (j, v) in row.iter().enumerate() {
            a.push(number(v, &format!("{field}[{j}]"))?);
        }
    }
    let vector = |name: &str| -> Result<Vec<f64>> {
        let field = format!("state_space.{name}");
        let list = numbers(required(ss, "state_space.", name)?, &field)?;
        if list.len() != n {
            return Err(SpecError::new(
                field,
                format!("{}, but a is {n}×{n}: {name} needs one entry per state", plural(list.len(), "entry", "entries")),
            ));
        }
        Ok(list)
    };
    let b = vector("b")?;
    let c = vector("c")?;
    let d_value = required(ss, "state_space.", "d")?;
    if d_value.is_array() {
        return Err(SpecError::new(
            "state_space.d",
            "expected a number, found an array (the controller is single-input single-output: write D[0][0] as a number)",
        ));
    }
    let d = number(d_value, "state_space.d")?;
    Ok(LinearController { input, form: crate::Form::StateSpace, a, b, c, d, output_limits_nm, anti_windup_gain: None })
}

fn transfer_function(value: &Value, input: Input, output_limits_nm: Option<(f64, f64)>) -> Result<LinearController> {
    let tf = object(value, "transfer_function")?;
    refuse_unknown(tf, "transfer_function.", TRANSFER_FUNCTION_FIELDS)?;
    let mut num = numbers(required(tf, "transfer_function.", "num")?, "transfer_function.num")?;
    let mut den = numbers(required(tf, "transfer_function.", "den")?, "transfer_function.den")?;
    if num.is_empty() {
        return Err(SpecError::new("transfer_function.num", "empty (give at least one coefficient; [0] is the zero controller)"));
    }
    if den.is_empty() {
        return Err(SpecError::new("transfer_function.den", "empty (give at least den[0], the coefficient of z^0)"));
    }
    let leading_zeros = |list: &[f64]| list.iter().take_while(|v| **v == 0.0).count();
    let (num_zeros, den_zeros) = (leading_zeros(&num), leading_zeros(&den));
    if den_zeros == den.len() {
        return Err(SpecError::new("transfer_function.den", "every coefficient is zero"));
    }
    if den_zeros > 0 {
        if num_zeros < den_zeros {
            return Err(SpecError::new(
                "transfer_function",
                format!(
                    "improper (not causal): num starts at z^-{num_zeros} but den at z^-{den_zeros}, so the output would need future inputs"
                ),
            ));
        }
        return Err(SpecError::new(
            "transfer_function.den[0]",
            format!(
                "must be non-zero (it normalises the system); num and den share the factor z^-{den_zeros}: drop their first {den_zeros} coefficients"
            ),
        ));
    }
    // Trailing zeros are coefficients of higher powers of z^-1 that are not there.
    for list in [&mut num, &mut den] {
        while list.len() > 1 && list.last() == Some(&0.0) {
            list.pop();
        }
    }
    let order = num.len().max(den.len()) - 1;
    if order > MAX_ORDER {
        return Err(SpecError::new(
            "transfer_function",
            format!("order {order}, more than the {MAX_ORDER} this armbench builds"),
        ));
    }
    Ok(LinearController::from_transfer_function(input, &num, &den, output_limits_nm))
}

fn limits(value: &Value) -> Result<(f64, f64)> {
    let field = "output_limits_nm";
    let list = numbers(value, field)?;
    let [lo, hi] = list[..] else {
        return Err(SpecError::new(field, format!("expected [lo, hi], found {}", plural(list.len(), "number", "numbers"))));
    };
    if lo >= hi {
        return Err(SpecError::new(field, format!("lo must be below hi, found [{lo}, {hi}]")));
    }
    Ok((lo, hi))
}

fn refuse_unknown(map: &Map<String, Value>, prefix: &str, known: &[&str]) -> Result<()> {
    match map.keys().find(|k| !known.contains(&k.as_str())) {
        Some(k) => Err(SpecError::new(format!("{prefix}{k}"), format!("unknown field (known: {})", known.join(", ")))),
        None => Ok(()),
    }
}

fn required<'v>(map: &'v Map<String, Value>, prefix: &str, name: &str) -> Result<&'v Value> {
    map.get(name).ok_or_else(|| SpecError::new(format!("{prefix}{name}"), "missing"))
}

fn object<'v>(value: &'v Value, field: &str) -> Result<&'v Map<String, Value>> {
    value.as_object().ok_or_else(|| SpecError::new(field, format!("expected an object, found {}", kind(value))))
}

fn array<'v>(value: &'v Value, field: &str) -> Result<&'v Vec<Value>> {
    value.as_array().ok_or_else(|| SpecError::new(field, format!("expected an array, found {}", kind(value))))
}

fn numbers(value: &Value, field: &str) -> Result<Vec<f64>> {
    array(value, field)?
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if v.is_array() {
                Err(SpecError::new(
                    format!("{field}[{i}]"),
                    "expected a number, found an array (this is a flat list: flatten a column or row matrix, e.g. B.flatten().tolist())",
                ))
            } else {
                number(v, &format!("{field}[{i}]"))
            }
        })
        .collect()
}

fn number(value: &Value, field: &str) -> Result<f64> {
    match value.as_f64() {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(SpecError::new(field, format!("not a finite number ({v})"))),
        None => Err(SpecError::new(field, format!("expected a number, found {}", kind(value)))),
    }
}

fn plural(n: usize, one: &str, many: &str) -> String {
    format!("{n} {}", if n == 1 { one } else { many })
}

fn kind(value: &Value) -> &'static str {
    match value {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// A document that is not JSON, in one line with its position; NaN and Infinity (which
/// Python's `json.dump` writes by default) and numbers beyond the f64 range get their own words.
fn syntax_error(json: &str, e: &serde_json::Error) -> SpecError {
    let at = format!("line {}, column {}", e.line(), e.column());
    let rest = json
        .lines()
        .nth(e.line().saturating_sub(1))
        .map(|line| {
            let start = line.char_indices().nth(e.column().saturating_sub(1)).map_or(line.len(), |(i, _)| i);
            &line[start..]
        })
        .unwrap_or("");
    let message = e.to_string();
    let non_finite_word = ["NaN", "Infinity", "-Infinity", "nan", "inf", "-inf"].iter().any(|w| rest.starts_with(w));
    let reason = if non_finite_word {
        "not a finite number: NaN and Infinity are not JSON, and every coefficient must be finite (Python: json.dump(..., allow_nan=False) catches them)".to_string()
    } else if message.starts_with("number out of range") {
        "not a finite number: beyond the range of f64".to_string()
    } else {
        // serde_json's message ends with " at line L column C", which `at` already says.
        let message = message.split(" at line ").next().unwrap_or(&message).to_string();
        format!("not valid JSON: {message}")
    };
    SpecError::new(format!("(document) {at}"), reason)
}
