//! Where things are in a scene file: key paths to line numbers and back, so that every
//! complaint about a scene can name the file, the line and the key.

use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Seg {
    Key(String),
    Index(usize),
}

/// A dotted key path such as `limits.joints.joint_1.velocity_rad_s` or `robot.initial_q[3]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyPath(pub Vec<Seg>);

impl KeyPath {
    /// Parses `a.b[2].c`; keys are bare (no quoting), indices in brackets.
    pub fn parse(text: &str) -> Option<Self> {
        let mut segs = Vec::new();
        for part in text.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if key.is_empty() {
                return None;
            }
            segs.push(Seg::Key(key.to_string()));
            while !rest.is_empty() {
                let close = rest.find(']')?;
                let index: usize = rest.get(1..close)?.parse().ok()?;
                segs.push(Seg::Index(index));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return None;
                }
            }
        }
        Some(Self(segs))
    }

    pub fn key(mut self, key: &str) -> Self {
        self.0.push(Seg::Key(key.to_string()));
        self
    }

    pub fn index(mut self, index: usize) -> Self {
        self.0.push(Seg::Index(index));
        self
    }

    /// Whether `self` is `other` or inside it.
    pub fn starts_with(&self, other: &KeyPath) -> bool {
        self.0.len() >= other.0.len() && self.0[..other.0.len()] == other.0[..]
    }
}

impl std::fmt::Display for KeyPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                Seg::Key(k) if i == 0 => write!(f, "{k}")?,
                Seg::Key(k) => write!(f, ".{k}")?,
                Seg::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// The text of a scene file with its parse tree's spans.
pub struct SourceMap<'a> {
    text: &'a str,
    root: Option<Spanned<DeTable<'a>>>,
}

impl<'a> SourceMap<'a> {
    /// A map of `text`; if it does not parse, lookups find nothing.
    pub fn new(text: &'a str) -> Self {
        Self {
            text,
            root: DeTable::parse(text).ok(),
        }
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, col)
    }

    /// The span of the value at `path`, if the file spells it out.
    pub fn span_of(&self, path: &KeyPath) -> Option<Range<usize>> {
        let root = self.root.as_ref()?;
        let mut table: &DeTable = root.get_ref();
        let mut value: Option<&Spanned<DeValue>> = None;
        for seg in &path.0 {
            let next = match (seg, value.map(|v| v.get_ref())) {
                (Seg::Key(k), None) => table.get(k.as_str())?,
                (Seg::Key(k), Some(DeValue::Table(t))) => {
                    table = t;
                    t.get(k.as_str())?
                }
                (Seg::Index(i), Some(DeValue::Array(a))) => a.get(*i)?,
                _ => return None,
            };
            value = Some(next);
        }
        value.map(|v| v.span())
    }

    /// The line of `path`, or of its closest spelled-out parent.
    pub fn line_of(&self, path: &KeyPath) -> Option<usize> {
        let mut p = path.clone();
        loop {
            if let Some(span) = self.span_of(&p) {
                return Some(self.line_col(span.start).0);
            }
            p.0.pop()?;
        }
    }

    /// The innermost key whose value contains byte `offset` (for parser messages).
    pub fn key_at(&self, offset: usize) -> Option<KeyPath> {
        let root = self.root.as_ref()?;
        let mut segs = find_in_table(root.get_ref(), offset)?;
        segs.reverse();
        Some(KeyPath(segs))
    }
}

/// The path (innermost first) to the key or value containing `offset`. A table's own span
/// need not cover its keys (a `[header]` table), so tables are always searched.
fn find_in_table(table: &DeTable, offset: usize) -> Option<Vec<Seg>> {
    for (k, v) in table.iter() {
        let here = Seg::Key(k.get_ref().to_string());
        if k.span().contains(&offset) {
            return Some(vec![here]);
        }
        if let Some(mut inner) = find_in_value(v, offset) {
            inner.push(here);
            return Some(inner);
        }
    }
    None
}

fn find_in_value(value: &Spanned<DeValue>, offset: usize) -> Option<Vec<Seg>> {
    match value.get_ref() {
        DeValue::Table(t) => {
            find_in_table(t, offset).or_else(|| value.span().contains(&offset).then(Vec::new))
        }
        DeValue::Array(a) => {
            for (i, e) in a.iter().enumerate() {
                if let Some(mut inner) = find_in_value(e, offset) {
                    inner.push(Seg::Index(i));
                    return Some(inner);
                }
            }
            value.span().contains(&offset).then(Vec::new)
        }
        _ => value.span().contains(&offset).then(Vec::new),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "name = \"x\"\n[robot]\ninitial_q = [0.0,\n  1.0]\n\n[[assert]]\nmetric = \"a\"\n[[assert]]\nmetric = \"b\"\n";

    #[test]
    fn finds_lines_of_keys_and_elements() {
        let map = SourceMap::new(TEXT);
        let q = KeyPath::parse("robot.initial_q[1]").unwrap();
        assert_eq!(map.line_of(&q), Some(4));
        assert_eq!(
            map.line_of(&KeyPath::parse("assert[1].metric").unwrap()),
            Some(9)
        );
        // A key that is not there falls back to its parent table's header.
        assert_eq!(map.line_of(&KeyPath::parse("robot.urdf").unwrap()), Some(2));
        assert_eq!(map.line_of(&KeyPath::parse("nothing").unwrap()), None);
    }

    #[test]
    fn names_the_key_under_an_offset() {
        let map = SourceMap::new(TEXT);
        let offset = TEXT.find("1.0").unwrap();
        assert_eq!(
            map.key_at(offset).unwrap().to_string(),
            "robot.initial_q[1]"
        );
        let offset = TEXT.find("\"b\"").unwrap();
        assert_eq!(map.key_at(offset).unwrap().to_string(), "assert[1].metric");
    }

    #[test]
    fn parses_and_prints_paths() {
        for p in ["a", "a.b", "a[0]", "a.b[2][3].c"] {
            assert_eq!(KeyPath::parse(p).unwrap().to_string(), p);
        }
        for bad in ["", "a..b", "a[x]", "a[1]b", ".a"] {
            assert!(KeyPath::parse(bad).is_none(), "{bad}");
        }
    }
}
