//! Mutations of case files for fuzz tests (the parser's unit test and tests/cli.rs): never
//! used by a run.
/// Deterministic xorshift generator (seed must be non-zero).
pub struct Rng(pub u64);
impl Rng {
    #[allow(clippy::should_implement_trait)] // reason: an endless generator, not an Iterator
    pub fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next() % n as u64) as usize
        }
    }
}

/// One random edit of a YAML text: delete a character or a line, duplicate a line, replace a
/// number by an invalid or extreme one, swap two keys, or insert a YAML-significant character.
pub fn mutate(text: &str, rng: &mut Rng) -> String {
    let lines: Vec<&str> = text.lines().collect();
    match rng.below(7) {
        0 => {
            // delete a char
            let chars: Vec<char> = text.chars().collect();
            let i = rng.below(chars.len());
            chars.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, c)| c).collect()
        }
        1 => {
            // duplicate a line
            let i = rng.below(lines.len());
            let mut out: Vec<&str> = lines.clone();
            out.insert(i, lines[i]);
            out.join("\n")
        }
        2 | 3 => {
            // replace a number
            let repl = ["-1", "0", "\"x\"", "1e400", "-0.0", ".nan", "99999999999999999999"][rng.below(7)];
            let bytes = text.as_bytes();
            let starts: Vec<usize> = (0..bytes.len())
                .filter(|&i| {
                    bytes[i].is_ascii_digit()
                        && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric() && bytes[i - 1] != b'.')
                })
                .collect();
            let i = starts[rng.below(starts.len())];
            let mut j = i;
            while j < bytes.len() && (bytes[j].is_ascii_digit() || b".eE-+".contains(&bytes[j])) {
                j += 1;
            }
            format!("{}{}{}", &text[..i], repl, &text[j..])
        }
        4 => {
            // swap the keys of two lines
            let keyed: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].contains(':')).collect();
            let a = keyed[rng.below(keyed.len())];
            let b = keyed[rng.below(keyed.len())];
            let (ka, ra) = lines[a].split_once(':').unwrap();
            let (kb, rb) = lines[b].split_once(':').unwrap();
            let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
            out[a] = format!("{}:{}", kb.trim_start(), ra);
            out[a] = format!("{}{}", &ka[..ka.len() - ka.trim_start().len()], out[a]);
            out[b] = format!("{}{}:{}", &kb[..kb.len() - kb.trim_start().len()], ka.trim_start(), rb);
            out.join("\n")
        }
        5 => {
            // delete a line
            let i = rng.below(lines.len());
            let mut out = lines.clone();
            out.remove(i);
            out.join("\n")
        }
        _ => {
            // insert a YAML-significant char
            let c = [':', '[', '{', '-', '\t', '!', '&', '*', ' ', '\n', '#', '\'', 'é'][rng.below(13)];
            let chars: Vec<char> = text.chars().collect();
            let i = rng.below(chars.len() + 1);
            let mut out: String = chars[..i].iter().collect();
            out.push(c);
            out.extend(&chars[i..]);
            out
        }
    }
}
