//! Mutations of TOML documents for fuzzing the parsers (issue 9, "Bad input").
//!
//! A case is one [`Edit`] of a valid document: a value replaced by one of any type (NaN,
//! infinities, huge, negative, strings, tables), a value scaled (a near-valid number that
//! passes the type check and probes the range checks and what runs after them), a key
//! removed, an unknown key inserted, or the text truncated or one byte changed. proptest
//! generates the edits and shrinks a failing one to a small value.
//!
//! Structured edits know which key they touched, so a harness can check the property the
//! issue asks for: a rejection names the field.
use proptest::prelude::*;
use toml::{Table, Value};

/// One step of a path from the document's root.
#[derive(Debug, Clone, PartialEq)]
pub enum Seg {
    Key(String),
    Idx(usize),
}

/// Every value below the root, depth first in key order.
pub fn nodes(t: &Table) -> Vec<Vec<Seg>> {
    fn walk(v: &Value, path: &mut Vec<Seg>, out: &mut Vec<Vec<Seg>>) {
        out.push(path.clone());
        match v {
            Value::Table(t) => {
                for (k, c) in t {
                    path.push(Seg::Key(k.clone()));
                    walk(c, path, out);
                    path.pop();
                }
            }
            Value::Array(a) => {
                for (i, c) in a.iter().enumerate() {
                    path.push(Seg::Idx(i));
                    walk(c, path, out);
                    path.pop();
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    walk(&Value::Table(t.clone()), &mut Vec::new(), &mut out);
    out.remove(0); // the root itself
    out
}

/// The last key of a path (an array element is named by its array's key).
pub fn key_of(path: &[Seg]) -> Option<String> {
    path.iter().rev().find_map(|s| match s {
        Seg::Key(k) => Some(k.clone()),
        Seg::Idx(_) => None,
    })
}

fn get_mut<'a>(root: &'a mut Value, path: &[Seg]) -> Option<&'a mut Value> {
    let mut v = root;
    for s in path {
        v = match (s, v) {
            (Seg::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Seg::Idx(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(v)
}

#[derive(Debug, Clone)]
pub enum Edit {
    /// Replace a value (any node) by this one.
    Replace(u64, Value),
    /// Multiply a number by this factor (integers saturate; other values unchanged).
    Scale(u64, f64),
    /// Remove a key or an array element.
    Remove(u64),
    /// Insert this unknown key into the table holding the chosen node.
    Unknown(u64, String),
    /// Cut the text at this fraction of its length.
    Truncate(u64),
    /// Overwrite one byte of the text.
    Splice(u64, u8),
}

/// A mutated document; `key` is the key a structured edit touched (None for text edits and
/// for edits that changed nothing), `inner` the keys inside a table it put there (a
/// rejection may name one of those instead).
#[derive(Debug, Clone, Default)]
pub struct Mutated {
    pub text: String,
    pub key: Option<String>,
    pub inner: Vec<String>,
}

/// Every key inside `v`.
fn inner_keys(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::Table(t) => {
            for (k, c) in t {
                out.push(k.clone());
                inner_keys(c, out);
            }
        }
        Value::Array(a) => a.iter().for_each(|c| inner_keys(c, out)),
        _ => {}
    }
}

/// Values of every TOML type, weighted to the ones that break range checks.
pub fn any_value() -> impl Strategy<Value = Value> {
    let float = prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        Just(-0.0),
        Just(-1.0),
        Just(1e300),
        Just(-1e300),
        Just(1e-300),
        any::<f64>(),
    ]
    .prop_map(Value::Float);
    let int = prop_oneof![
        Just(0i64),
        Just(-1),
        Just(i64::MAX),
        Just(i64::MIN),
        0i64..10,
        any::<i64>()
    ]
    .prop_map(Value::Integer);
    let leaf = prop_oneof![
        4 => float,
        3 => int,
        2 => "[a-z0-9 ._/-]{0,8}".prop_map(Value::String),
        1 => any::<bool>().prop_map(Value::Boolean),
    ];
    leaf.prop_recursive(2, 8, 3, |inner| {
        prop_oneof![
            proptest::collection::vec(inner.clone(), 0..3).prop_map(Value::Array),
            proptest::collection::btree_map("[a-z_]{1,6}", inner, 0..3)
                .prop_map(|m| Value::Table(m.into_iter().collect())),
        ]
    })
}

/// Factors that keep a number's type but move it across its allowed range.
pub fn scale_factor() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(-1.0),
        Just(0.0),
        Just(1e-6),
        Just(0.5),
        Just(2.0),
        Just(1e3),
        Just(1e6),
        Just(f64::NAN),
    ]
}

pub fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<u64>(), any_value()).prop_map(|(i, v)| Edit::Replace(i, v)),
        4 => (any::<u64>(), scale_factor()).prop_map(|(i, f)| Edit::Scale(i, f)),
        2 => any::<u64>().prop_map(Edit::Remove),
        1 => (any::<u64>(), "[a-z_]{1,8}").prop_map(|(i, k)| Edit::Unknown(i, format!("{k}_unknown"))),
        1 => any::<u64>().prop_map(Edit::Truncate),
        1 => (any::<u64>(), any::<u8>()).prop_map(|(i, b)| Edit::Splice(i, b)),
    ]
}

/// Position `raw` in a sequence of `len` (> 0) items.
pub fn pos(raw: u64, len: usize) -> usize {
    (raw % len as u64) as usize
}

/// Apply `edit` to `text` (a valid document that parses as `base`).
pub fn apply(text: &str, base: &Table, edit: &Edit) -> Mutated {
    let text_edit = |at: usize, f: &dyn Fn(&mut Vec<u8>, usize)| {
        let mut b = text.as_bytes().to_vec();
        let at = at.min(b.len().saturating_sub(1));
        f(&mut b, at);
        Mutated {
            text: String::from_utf8_lossy(&b).into_owned(),
            ..Mutated::default()
        }
    };
    match edit {
        Edit::Truncate(i) => return text_edit(pos(*i, text.len() + 1), &|b, at| b.truncate(at)),
        Edit::Splice(i, byte) => {
            return text_edit(pos(*i, text.len().max(1)), &|b, at| {
                if at < b.len() {
                    b[at] = *byte
                }
            })
        }
        _ => {}
    }
    let paths = nodes(base);
    let mut root = Value::Table(base.clone());
    let unchanged = || Mutated {
        text: text.to_string(),
        ..Mutated::default()
    };
    let mut inner = Vec::new();
    if paths.is_empty() {
        return unchanged();
    }
    let key = match edit {
        Edit::Replace(i, v) => {
            let p = &paths[pos(*i, paths.len())];
            *get_mut(&mut root, p).expect("path from nodes()") = v.clone();
            inner_keys(v, &mut inner);
            key_of(p)
        }
        Edit::Scale(i, f) => {
            let p = &paths[pos(*i, paths.len())];
            let slot = get_mut(&mut root, p).expect("path from nodes()");
            match slot {
                Value::Float(x) => *x *= f,
                Value::Integer(n) => *n = (*n as f64 * f) as i64, // saturating cast
                _ => return unchanged(),
            }
            key_of(p)
        }
        Edit::Remove(i) => {
            let p = &paths[pos(*i, paths.len())];
            let (last, parent) = p.split_last().expect("non-empty path");
            match (get_mut(&mut root, parent), last) {
                (Some(Value::Table(t)), Seg::Key(k)) => {
                    t.remove(k);
                }
                (Some(Value::Array(a)), Seg::Idx(n)) => {
                    a.remove(*n);
                }
                _ => return unchanged(),
            }
            key_of(p)
        }
        Edit::Unknown(i, k) => {
            let p = &paths[pos(*i, paths.len())];
            // The innermost table on the path (or the root).
            let mut depth = p.len();
            loop {
                if let Some(Value::Table(_)) = get_mut(&mut root, &p[..depth]) {
                    break;
                }
                depth -= 1;
            }
            if let Some(Value::Table(t)) = get_mut(&mut root, &p[..depth]) {
                t.insert(k.clone(), Value::Integer(1));
            }
            Some(k.clone())
        }
        Edit::Truncate(_) | Edit::Splice(..) => unreachable!("handled above"),
    };
    match toml::to_string(&root) {
        Ok(text) => Mutated { text, key, inner },
        // A value TOML cannot write in that place (e.g. a table after an array of tables
        // in some layouts): keep the original, which the harness treats as unchanged.
        Err(_) => unchanged(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "a = 1\n[s]\nx_m = 2.5\nlist = [1, 2]\n[[t]]\ny = \"z\"\n";

    #[test]
    fn nodes_lists_every_value_below_the_root() {
        let t: Table = toml::from_str(DOC).unwrap();
        let n = nodes(&t);
        // a, s, s.list, s.list[0], s.list[1], s.x_m, t, t[0], t[0].y
        assert_eq!(n.len(), 9, "{n:?}");
        assert_eq!(
            key_of(&[Seg::Key("t".into()), Seg::Idx(0)]),
            Some("t".into())
        );
    }

    #[test]
    fn structured_edits_name_their_key_and_change_the_document() {
        let t: Table = toml::from_str(DOC).unwrap();
        let paths = nodes(&t);
        let x = paths
            .iter()
            .position(|p| key_of(p).as_deref() == Some("x_m"))
            .unwrap() as u64;
        let m = apply(DOC, &t, &Edit::Scale(x, -1.0));
        assert_eq!(m.key.as_deref(), Some("x_m"));
        let back: Table = toml::from_str(&m.text).unwrap();
        assert_eq!(back["s"]["x_m"].as_float(), Some(-2.5));
        let m = apply(DOC, &t, &Edit::Remove(x));
        let back: Table = toml::from_str(&m.text).unwrap();
        assert!(back["s"].get("x_m").is_none());
        let m = apply(DOC, &t, &Edit::Unknown(x, "zz".into()));
        let back: Table = toml::from_str(&m.text).unwrap();
        assert_eq!(back["s"]["zz"].as_integer(), Some(1));
    }
}
