//! A keyword argument's value as it arrives from Python ([`Value`]), and its conversions to the
//! configuration's types. A value of the wrong kind is [`Error::Type`], a value of the right kind that
//! no field can hold (a wrong length, an int out of range) [`Error::Invalid`]; ranges that depend on
//! other fields are checked by [`super::EnvConfig::validated`].

use crate::params::{num, Error, Shown};

/// A keyword argument's value, as it arrives from Python.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    None,
    Bool(bool),
    Int(i64),
    /// An int beyond the range of `i64`, as its decimal digits.
    BigInt(String),
    Float(f64),
    Text(String),
    List(Vec<Value>),
}

impl Value {
    /// A list of floats.
    pub fn reals(v: &[f64]) -> Value {
        Value::List(v.iter().map(|x| Value::Float(*x)).collect())
    }

    /// A set of arms as the list of their numbers 1-4.
    pub fn arms(a: &[bool; 4]) -> Value {
        Value::List((0..4).filter(|k| a[*k]).map(|k| Value::Int(k as i64 + 1)).collect())
    }

    /// A string.
    pub fn text(s: &str) -> Value {
        Value::Text(s.to_string())
    }
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::None => write!(f, "None"),
            Value::Bool(b) => write!(f, "{}", if *b { "True" } else { "False" }),
            Value::Int(i) => write!(f, "{i}"),
            Value::BigInt(digits) => write!(f, "{digits}"),
            Value::Float(x) => write!(f, "{}", num(*x)),
            Value::Text(s) => write!(f, "{s:?}"),
            Value::List(v) => {
                write!(f, "(")?;
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        write!(f, ", ")?;
                    }
                    write!(f, "{x}")?;
                }
                write!(f, ")")
            }
        }
    }
}

impl Shown for Value {
    fn shown(&self) -> String {
        self.to_string()
    }
}

pub fn real(name: &str, v: &Value) -> Result<f64, Error> {
    match v {
        Value::Int(i) => Ok(*i as f64),
        // Decimal digits always parse (to infinity beyond f64's range, which the range checks refuse).
        Value::BigInt(digits) => Ok(digits.parse().unwrap_or(f64::INFINITY)),
        Value::Float(x) => Ok(*x),
        _ => Err(Error::type_error(name, v, "a real number")),
    }
}

pub fn reals<const N: usize>(name: &str, v: &Value) -> Result<[f64; N], Error> {
    match v {
        Value::List(items) if items.len() == N => {
            let mut out = [0.0; N];
            for (o, x) in out.iter_mut().zip(items) {
                *o = real(name, x)?;
            }
            Ok(out)
        }
        Value::List(items) => Err(Error::invalid(
            name,
            v,
            format!("must have {N} entries, got {}", items.len()),
        )),
        _ => Err(Error::type_error(name, v, &format!("a sequence of {N} real numbers"))),
    }
}

/// At most `N` reals, given as a sequence.
pub fn reals_up_to<const N: usize>(name: &str, v: &Value) -> Result<Vec<f64>, Error> {
    match v {
        Value::List(items) if items.len() <= N => items.iter().map(|x| real(name, x)).collect(),
        Value::List(items) => Err(Error::invalid(
            name,
            v,
            format!("must have at most {N} entries, got {}", items.len()),
        )),
        _ => Err(Error::type_error(
            name,
            v,
            &format!("a sequence of at most {N} real numbers"),
        )),
    }
}

pub fn boolean(name: &str, v: &Value) -> Result<bool, Error> {
    match v {
        Value::Bool(b) => Ok(*b),
        _ => Err(Error::type_error(name, v, "a bool")),
    }
}

pub fn text<'a>(name: &str, v: &'a Value) -> Result<&'a str, Error> {
    match v {
        Value::Text(s) => Ok(s),
        _ => Err(Error::type_error(name, v, "a string")),
    }
}

/// An int in `min..=max`.
pub fn int_in(name: &str, v: &Value, min: i64, max: i64) -> Result<usize, Error> {
    match v {
        Value::Int(i) if (min..=max).contains(i) => Ok(*i as usize),
        Value::Int(_) | Value::BigInt(_) => Err(Error::invalid(name, v, format!("must be an int in {min}..={max}"))),
        _ => Err(Error::type_error(name, v, "an int")),
    }
}

/// A set of arms given as arm numbers 1-4.
pub fn arms(name: &str, v: &Value) -> Result<[bool; 4], Error> {
    let items = match v {
        Value::List(items) => items,
        Value::Int(_) => return arms(name, &Value::List(vec![v.clone()])),
        _ => return Err(Error::type_error(name, v, "a sequence of arm numbers 1-4")),
    };
    let mut set = [false; 4];
    for x in items {
        match x {
            Value::Int(i) if (1..=4).contains(i) => set[*i as usize - 1] = true,
            _ => return Err(Error::invalid(name, v, "arm numbers must be 1, 2, 3 or 4")),
        }
    }
    Ok(set)
}

/// A (low, high) pair of reals; whether it is a valid range (finite, ordered, bounded below) is checked
/// with the field it sets, by `validated` (`params::check_range`).
pub fn range(name: &str, v: &Value) -> Result<(f64, f64), Error> {
    let [lo, hi] = reals::<2>(name, v)?;
    Ok((lo, hi))
}
