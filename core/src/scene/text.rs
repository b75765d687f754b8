//! The pre-scan of a scene's JSON text: what `serde_json` cannot locate by field.
//!
//! `serde_json` rejects `NaN` and `Infinity` as a syntax error at a line and column, keeps the
//! last of two equal keys without a word, and gives a number beyond the double range
//! (`1e400`) as a syntax error. The scan walks the text once, keeps the key path, and reports
//! each of these with the JSON pointer of its field. Non-JSON number literals (and numbers
//! beyond the range) are replaced by `null` in the value, so that the rest of the scene is
//! still checked; their pointers are in [`SceneText::replaced`] (so the type error of that
//! `null` is not reported a second time). Any other syntax error is reported by `serde_json`
//! at pointer `/` with its line and column.

use super::error::{SceneError, err};
use serde_json::Value;

/// A scene's JSON text after the pre-scan.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneText {
    /// The parsed value (non-JSON number literals replaced by `null`; of repeated keys the
    /// last one).
    pub value: Value,
    /// The problems found in the text: non-JSON number literals and repeated keys.
    pub errors: Vec<SceneError>,
    /// Pointers of the literals replaced by `null`.
    pub replaced: Vec<String>,
}

/// Scan and parse a scene's JSON text.
///
/// # Errors
/// A syntax error other than the ones [`SceneText`] carries: one error at pointer `/` with
/// the line and column.
pub fn read(text: &str) -> Result<SceneText, Vec<SceneError>> {
    let mut scan = Scanner {
        s: text.as_bytes(),
        pos: 0,
        path: Vec::new(),
        errors: Vec::new(),
        bad: Vec::new(),
    };
    // On a syntax error the scan stops; serde_json then names the line and column.
    let scanned = scan.value().is_ok();
    let mut patched = String::with_capacity(text.len());
    let mut at = 0;
    if scanned {
        for &(a, b, _) in &scan.bad {
            patched.push_str(&text[at..a]);
            patched.push_str("null");
            at = b;
        }
    }
    patched.push_str(&text[at..]);
    let value: Value = serde_json::from_str(&patched).map_err(|e| {
        vec![err(
            "/",
            format!(
                "invalid JSON at line {} column {}: {e}",
                e.line(),
                e.column()
            ),
            Value::Null,
        )]
    })?;
    let mut errors = scan.errors;
    for e in &mut errors {
        if e.value.is_null()
            && let Some(v) = value.pointer(&e.pointer)
        {
            e.value = v.clone();
        }
    }
    Ok(SceneText {
        value,
        errors,
        replaced: scan.bad.into_iter().map(|(_, _, p)| p).collect(),
    })
}

/// Escape one key for a JSON pointer (RFC 6901).
fn escape(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}

struct Scanner<'a> {
    s: &'a [u8],
    pos: usize,
    path: Vec<String>,
    errors: Vec<SceneError>,
    /// (start, end, pointer) of each literal to replace by null.
    bad: Vec<(usize, usize, String)>,
}

/// The deepest nesting the scan follows: serde_json's recursion limit (128).
const MAX_DEPTH: usize = 128;

/// A syntax error (reported by serde_json).
struct Syntax;

impl Scanner<'_> {
    fn pointer(&self) -> String {
        if self.path.is_empty() {
            "/".into()
        } else {
            self.path.iter().map(|k| format!("/{k}")).collect()
        }
    }

    fn ws(&mut self) {
        while self
            .s
            .get(self.pos)
            .is_some_and(|c| matches!(c, b' ' | b'\t' | b'\n' | b'\r'))
        {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.ws();
        self.s.get(self.pos).copied()
    }

    fn expect(&mut self, c: u8) -> Result<(), Syntax> {
        if self.peek() == Some(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(Syntax)
        }
    }

    fn value(&mut self) -> Result<(), Syntax> {
        // Deeper than serde_json's own limit: stop (serde_json then reports "recursion limit
        // exceeded" at the line and column) rather than recurse until the stack overflows.
        if self.path.len() > MAX_DEPTH {
            return Err(Syntax);
        }
        match self.peek().ok_or(Syntax)? {
            b'{' => self.object(),
            b'[' => self.array(),
            b'"' => self.string().map(|_| ()),
            _ => self.scalar(),
        }
    }

    fn object(&mut self) -> Result<(), Syntax> {
        self.expect(b'{')?;
        let mut keys: Vec<String> = Vec::new();
        if self.peek() == Some(b'}') {
            self.pos += 1;
            return Ok(());
        }
        loop {
            let key = self.string()?;
            self.expect(b':')?;
            self.path.push(escape(&key));
            if keys.contains(&key) {
                self.errors.push(err(
                    self.pointer(),
                    format!("duplicate key `{key}`: a JSON object must not repeat a key"),
                    Value::Null,
                ));
            } else {
                keys.push(key);
            }
            self.value()?;
            self.path.pop();
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b'}') => {
                    self.pos += 1;
                    return Ok(());
                }
                _ => return Err(Syntax),
            }
        }
    }

    fn array(&mut self) -> Result<(), Syntax> {
        self.expect(b'[')?;
        if self.peek() == Some(b']') {
            self.pos += 1;
            return Ok(());
        }
        let mut i = 0usize;
        loop {
            self.path.push(i.to_string());
            self.value()?;
            self.path.pop();
            i += 1;
            match self.peek() {
                Some(b',') => self.pos += 1,
                Some(b']') => {
                    self.pos += 1;
                    return Ok(());
                }
                _ => return Err(Syntax),
            }
        }
    }

    /// A string token, decoded.
    fn string(&mut self) -> Result<String, Syntax> {
        if self.peek() != Some(b'"') {
            return Err(Syntax);
        }
        let start = self.pos;
        self.pos += 1;
        loop {
            match self.s.get(self.pos).ok_or(Syntax)? {
                b'\\' => self.pos += 2,
                b'"' => {
                    self.pos += 1;
                    break;
                }
                _ => self.pos += 1,
            }
        }
        let raw =
            std::str::from_utf8(&self.s[start..self.pos.min(self.s.len())]).map_err(|_| Syntax)?;
        serde_json::from_str(raw).map_err(|_| Syntax)
    }

    /// A number, `true`, `false`, `null`, or a non-JSON number literal (`NaN`, `Infinity`,
    /// `-inf`, ...: recorded and replaced by null). Anything else is a syntax error.
    fn scalar(&mut self) -> Result<(), Syntax> {
        let start = self.pos;
        while self
            .s
            .get(self.pos)
            .is_some_and(|c| c.is_ascii_alphanumeric() || matches!(c, b'-' | b'+' | b'.' | b'_'))
        {
            self.pos += 1;
        }
        let tok = std::str::from_utf8(&self.s[start..self.pos]).map_err(|_| Syntax)?;
        if matches!(tok, "true" | "false" | "null") {
            return Ok(());
        }
        let word = tok.trim_start_matches(['-', '+']).to_ascii_lowercase();
        let message = if matches!(word.as_str(), "nan" | "inf" | "infinity") {
            format!("`{tok}` is not a JSON number: every number must be finite")
        } else if tok.starts_with(|c: char| c == '-' || c.is_ascii_digit()) {
            match tok.parse::<f64>() {
                Ok(x) if x.is_finite() => return Ok(()),
                Ok(_) => format!("`{tok}` is beyond the range of a double (about 1.8e308)"),
                Err(_) => return Err(Syntax),
            }
        } else {
            return Err(Syntax);
        };
        let pointer = self.pointer();
        self.errors.push(err(pointer.clone(), message, tok));
        self.bad.push((start, self.pos, pointer));
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nesting_beyond_the_limit_is_a_syntax_error_not_a_stack_overflow() {
        for n in [129, 200, 100_000] {
            let text = format!("{}{}", "[".repeat(n), "]".repeat(n));
            let e = read(&text).unwrap_err();
            assert_eq!(e.len(), 1);
            assert_eq!(e[0].pointer, "/");
            assert!(e[0].message.contains("recursion limit"), "{}", e[0].message);
        }
        let ok = format!("{}{}", "[".repeat(100), "]".repeat(100));
        assert!(read(&ok).is_ok());
    }

    #[test]
    fn nan_and_infinity_literals_are_located_and_replaced() {
        let t = read(r#"{"fluid": {"viscosity": NaN}, "body_force": [-Infinity, 1e400]}"#).unwrap();
        let p: Vec<&str> = t.errors.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(p, ["/fluid/viscosity", "/body_force/0", "/body_force/1"]);
        assert_eq!(t.replaced, p);
        assert_eq!(t.errors[0].value, Value::String("NaN".into()));
        assert_eq!(t.value["fluid"]["viscosity"], Value::Null);
    }

    #[test]
    fn repeated_keys_are_located() {
        let t = read(r#"{"grid": {"nx": 8, "ny": 8, "nx": 16}, "a~/b": 1, "a~/b": 2}"#).unwrap();
        let p: Vec<&str> = t.errors.iter().map(|e| e.pointer.as_str()).collect();
        assert_eq!(p, ["/grid/nx", "/a~0~1b"]);
        assert_eq!(t.errors[0].value, serde_json::json!(16));
        assert!(t.replaced.is_empty());
    }

    #[test]
    fn other_syntax_errors_name_line_and_column() {
        for bad in [
            "{\"grid\": ",
            "{\"a\": tru}",
            "{\"a\": 1,}",
            "[1 2]",
            "{\"a\" 1}",
        ] {
            let e = read(bad).unwrap_err();
            assert_eq!(e.len(), 1, "{bad}");
            assert_eq!(e[0].pointer, "/");
            assert!(e[0].message.contains("line 1"), "{bad}: {}", e[0].message);
        }
        assert!(read(r#"{"s": "a \" b \\", "n": -1.5e-3, "t": [true, false, null]}"#).is_ok());
    }
}
