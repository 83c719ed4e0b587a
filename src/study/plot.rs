//! A work–precision plot as PNG, in plain Rust with no dependencies and no system fonts: an RGB
//! raster, lines and markers, a built-in 5×7 bitmap font (upper case), log–log axes with decade
//! ticks, and a PNG encoder (zlib stored blocks).

/// One curve: a label and its (x, y) points (both > 0).
pub struct Curve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

const W: usize = 1100;
const H: usize = 600;
const LEFT: i64 = 100;
const RIGHT: i64 = 420;
const TOP: i64 = 50;
const BOTTOM: i64 = 70;
const PALETTE: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

struct Canvas {
    px: Vec<u8>,
}

impl Canvas {
    fn new() -> Canvas {
        Canvas { px: vec![255; W * H * 3] }
    }
    fn set(&mut self, x: i64, y: i64, c: [u8; 3]) {
        if x >= 0 && y >= 0 && (x as usize) < W && (y as usize) < H {
            let i = (y as usize * W + x as usize) * 3;
            self.px[i..i + 3].copy_from_slice(&c);
        }
    }
    fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: [u8; 3]) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.set(x, y, c);
            }
        }
    }
    /// A line of width `w` (pixels), by stamping squares along Bresenham's line.
    fn line(&mut self, (mut x0, mut y0): (i64, i64), (x1, y1): (i64, i64), w: i64, c: [u8; 3]) {
        let (dx, dy) = ((x1 - x0).abs(), -(y1 - y0).abs());
        let (sx, sy) = (if x0 < x1 { 1 } else { -1 }, if y0 < y1 { 1 } else { -1 });
        let mut err = dx + dy;
        let r = (w - 1) / 2;
        loop {
            self.rect(x0 - r, y0 - r, x0 - r + w - 1, y0 - r + w - 1, c);
            if x0 == x1 && y0 == y1 {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x0 += sx;
            }
            if e2 <= dx {
                err += dx;
                y0 += sy;
            }
        }
    }
    /// Text at (x, y) (top left), `scale` pixels per font dot; upper case only.
    fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: [u8; 3]) {
        for (i, ch) in s.chars().enumerate() {
            let g = glyph(ch.to_ascii_uppercase());
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0b10000 >> col) != 0 {
                        let (px, py) = (x + (i as i64 * 6 + col) * scale, y + row as i64 * scale);
                        self.rect(px, py, px + scale - 1, py + scale - 1, c);
                    }
                }
            }
        }
    }
}

fn text_width(s: &str, scale: i64) -> i64 {
    (s.chars().count() as i64 * 6 - 1).max(0) * scale
}

/// 5×7 glyphs, one byte per row (bit 4 the leftmost dot).
fn glyph(c: char) -> [u8; 7] {
    match c {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        ' ' => [0; 7],
        '.' => [0, 0, 0, 0, 0, 0x0C, 0x0C],
        ',' => [0, 0, 0, 0, 0x0C, 0x04, 0x08],
        '-' | '–' => [0, 0, 0, 0x1F, 0, 0, 0],
        '+' => [0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0],
        '_' => [0, 0, 0, 0, 0, 0, 0x1F],
        ':' => [0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0],
        '=' => [0, 0, 0x1F, 0, 0x1F, 0, 0],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '/' => [0, 0x01, 0x02, 0x04, 0x08, 0x10, 0],
        '[' => [0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E],
        ']' => [0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E],
        '@' => [0x0E, 0x11, 0x01, 0x0D, 0x15, 0x15, 0x0E],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '*' => [0, 0x04, 0x15, 0x0E, 0x15, 0x04, 0],
        '^' => [0x04, 0x0A, 0x11, 0, 0, 0, 0],
        '<' => [0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02],
        '>' => [0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08],
        '|' => [0x04; 7],
        _ => [0x0E, 0x11, 0x01, 0x02, 0x04, 0, 0x04],
    }
}

/// The decade range [lo, hi] (powers of ten) that holds `v`, at least one decade wide.
fn decades(v: impl Iterator<Item = f64>) -> (i32, i32) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in v {
        lo = lo.min(x.log10());
        hi = hi.max(x.log10());
    }
    if !lo.is_finite() {
        return (-1, 0);
    }
    let (mut a, mut b) = (lo.floor() as i32, hi.ceil() as i32);
    if a == b {
        a -= 1;
        b += 1;
    }
    (a, b)
}

/// Error (y) against wall time (x), log–log, one curve per entry; a PNG file's bytes.
pub fn work_precision(title: &str, xlabel: &str, ylabel: &str, curves: &[Curve]) -> Vec<u8> {
    let mut c = Canvas::new();
    let black = [0, 0, 0];
    let grid = [225, 225, 225];
    let minor = [242, 242, 242];
    let (x0, x1, y0, y1) = (LEFT, W as i64 - RIGHT, TOP, H as i64 - BOTTOM);
    let all = || curves.iter().flat_map(|cv| cv.points.iter());
    let (xa, xb) = decades(all().map(|p| p.0));
    let (ya, yb) = decades(all().map(|p| p.1));
    let px = |x: f64| x0 + ((x.log10() - xa as f64) / (xb - xa) as f64 * (x1 - x0) as f64).round() as i64;
    let py = |y: f64| y1 - ((y.log10() - ya as f64) / (yb - ya) as f64 * (y1 - y0) as f64).round() as i64;
    // grid: minor (2..9 per decade) then decades with labels
    for d in xa..xb {
        for m in 2..10 {
            let x = px(m as f64 * 10f64.powi(d));
            c.line((x, y0), (x, y1), 1, minor);
        }
    }
    for d in ya..yb {
        for m in 2..10 {
            let y = py(m as f64 * 10f64.powi(d));
            c.line((x0, y), (x1, y), 1, minor);
        }
    }
    for d in xa..=xb {
        let x = px(10f64.powi(d));
        c.line((x, y0), (x, y1), 1, grid);
        let s = format!("1E{d}");
        c.text(x - text_width(&s, 2) / 2, y1 + 10, &s, 2, black);
    }
    for d in ya..=yb {
        let y = py(10f64.powi(d));
        c.line((x0, y), (x1, y), 1, grid);
        let s = format!("1E{d}");
        c.text(x0 - 10 - text_width(&s, 2), y - 7, &s, 2, black);
    }
    // frame
    c.line((x0, y0), (x1, y0), 1, black);
    c.line((x0, y1), (x1, y1), 1, black);
    c.line((x0, y0), (x0, y1), 1, black);
    c.line((x1, y0), (x1, y1), 1, black);
    c.text((x0 + x1) / 2 - text_width(xlabel, 2) / 2, y1 + 40, xlabel, 2, black);
    c.text(x0 - 10 - text_width(ylabel, 2).min(x0 - 20), y0 - 30, ylabel, 2, black);
    c.text(x0 + 60, 12, title, 2, black);
    // curves and legend
    let mut ly = y0;
    for (i, cv) in curves.iter().enumerate() {
        let col = PALETTE[i % PALETTE.len()];
        let mut pts: Vec<(i64, i64)> = cv.points.iter().map(|&(x, y)| (px(x), py(y))).collect();
        pts.sort();
        for w in pts.windows(2) {
            c.line(w[0], w[1], 3, col);
        }
        for &(x, y) in &pts {
            c.rect(x - 4, y - 4, x + 4, y + 4, col);
        }
        c.line((x1 + 15, ly + 6), (x1 + 45, ly + 6), 3, col);
        c.rect(x1 + 26, ly + 2, x1 + 34, ly + 10, col);
        let label = if cv.points.is_empty() { format!("{} (NO DATA)", cv.label) } else { cv.label.clone() };
        let max_chars = ((RIGHT - 60) / 12) as usize;
        let chars: Vec<char> = label.chars().collect();
        for part in chars.chunks(max_chars) {
            c.text(x1 + 52, ly, &part.iter().collect::<String>(), 2, black);
            ly += 20;
        }
        ly += 8;
    }
    if all().next().is_none() {
        c.text(
            (x0 + x1) / 2 - text_width("NO POSITIVE ERRORS TO PLOT", 2) / 2,
            (y0 + y1) / 2,
            "NO POSITIVE ERRORS TO PLOT",
            2,
            [150, 0, 0],
        );
    }
    png(&c.px, W, H)
}

fn crc32(data: &[u8]) -> u32 {
    let mut table = [0u32; 256];
    for (n, t) in table.iter_mut().enumerate() {
        let mut c = n as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
        *t = c;
    }
    let mut c = 0xFFFF_FFFFu32;
    for &b in data {
        c = table[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
    }
    c ^ 0xFFFF_FFFF
}

fn chunk(out: &mut Vec<u8>, kind: &[u8; 4], data: &[u8]) {
    out.extend_from_slice(&(data.len() as u32).to_be_bytes());
    let mut body = kind.to_vec();
    body.extend_from_slice(data);
    out.extend_from_slice(&body);
    out.extend_from_slice(&crc32(&body).to_be_bytes());
}

/// Bits into bytes, least significant bit first (DEFLATE's order).
struct Bits {
    out: Vec<u8>,
    acc: u64,
    n: u32,
}

impl Bits {
    fn put(&mut self, v: u32, len: u32) {
        self.acc |= (v as u64) << self.n;
        self.n += len;
        while self.n >= 8 {
            self.out.push(self.acc as u8);
            self.acc >>= 8;
            self.n -= 8;
        }
    }
    /// A Huffman code (written most significant bit first).
    fn code(&mut self, code: u32, len: u32) {
        self.put(code.reverse_bits() >> (32 - len), len);
    }
    fn finish(mut self) -> Vec<u8> {
        if self.n > 0 {
            self.out.push(self.acc as u8);
        }
        self.out
    }
}

const LEN_BASE: [u16; 29] = [
    3, 4, 5, 6, 7, 8, 9, 10, 11, 13, 15, 17, 19, 23, 27, 31, 35, 43, 51, 59, 67, 83, 99, 115, 131, 163, 195,
    227, 258,
];
const LEN_EXTRA: [u8; 29] =
    [0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0];
const DIST_BASE: [u16; 30] = [
    1, 2, 3, 4, 5, 7, 9, 13, 17, 25, 33, 49, 65, 97, 129, 193, 257, 385, 513, 769, 1025, 1537, 2049, 3073,
    4097, 6145, 8193, 12289, 16385, 24577,
];
const DIST_EXTRA: [u8; 30] =
    [0, 0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13];

/// One literal/length symbol with the fixed Huffman code.
fn fixed_symbol(b: &mut Bits, sym: u32) {
    match sym {
        0..=143 => b.code(0x30 + sym, 8),
        144..=255 => b.code(0x190 + sym - 144, 9),
        256..=279 => b.code(sym - 256, 7),
        _ => b.code(0xC0 + sym - 280, 8),
    }
}

/// DEFLATE with the fixed Huffman code, matching only at the distances in `dists` (the pixel
/// to the left and the one above suit a plot: long runs of equal pixels and equal rows).
fn deflate_fixed(data: &[u8], dists: &[usize]) -> Vec<u8> {
    let mut b = Bits { out: Vec::new(), acc: 0, n: 0 };
    b.put(1, 1); // final block
    b.put(1, 2); // fixed Huffman
    let mut i = 0;
    while i < data.len() {
        let (mut best, mut best_d) = (0usize, 0usize);
        for &d in dists {
            if d == 0 || d > i || d > 32768 {
                continue;
            }
            let mut l = 0;
            while l < 258 && i + l < data.len() && data[i + l] == data[i + l - d] {
                l += 1;
            }
            if l > best {
                best = l;
                best_d = d;
            }
        }
        if best >= 3 {
            let li = LEN_BASE.iter().rposition(|&x| x as usize <= best).unwrap_or(0);
            fixed_symbol(&mut b, 257 + li as u32);
            b.put((best - LEN_BASE[li] as usize) as u32, LEN_EXTRA[li] as u32);
            let di = DIST_BASE.iter().rposition(|&x| x as usize <= best_d).unwrap_or(0);
            b.code(di as u32, 5);
            b.put((best_d - DIST_BASE[di] as usize) as u32, DIST_EXTRA[di] as u32);
            i += best;
        } else {
            fixed_symbol(&mut b, data[i] as u32);
            i += 1;
        }
    }
    fixed_symbol(&mut b, 256);
    b.finish()
}

fn adler32(data: &[u8]) -> u32 {
    let (mut a, mut b) = (1u32, 0u32);
    for &x in data {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    (b << 16) | a
}

/// An 8-bit RGB PNG (rows unfiltered, compressed by [`deflate_fixed`]).
pub fn png(rgb: &[u8], w: usize, h: usize) -> Vec<u8> {
    let mut raw = Vec::with_capacity((w * 3 + 1) * h);
    for row in rgb.chunks(w * 3) {
        raw.push(0);
        raw.extend_from_slice(row);
    }
    let mut z = vec![0x78, 0x01];
    z.extend(deflate_fixed(&raw, &[3, w * 3 + 1]));
    z.extend_from_slice(&adler32(&raw).to_be_bytes());
    let mut out = vec![0x89, b'P', b'N', b'G', 0x0D, 0x0A, 0x1A, 0x0A];
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&(w as u32).to_be_bytes());
    ihdr.extend_from_slice(&(h as u32).to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &z);
    chunk(&mut out, b"IEND", &[]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_iend() {
        // the well-known CRC of an empty IEND chunk
        assert_eq!(crc32(b"IEND"), 0xAE42_6082);
    }

    /// A DEFLATE decoder for one fixed-Huffman block (what [`deflate_fixed`] writes).
    fn inflate_fixed(z: &[u8]) -> Vec<u8> {
        let mut pos = 0usize;
        let mut bit = || {
            let b = (z[pos / 8] >> (pos % 8)) & 1;
            pos += 1;
            b as u32
        };
        let bits = |n: u32, bit: &mut dyn FnMut() -> u32| (0..n).fold(0, |acc, i| acc | (bit() << i));
        assert_eq!(bit(), 1, "final block");
        assert_eq!(bits(2, &mut bit), 1, "fixed Huffman");
        let mut out: Vec<u8> = Vec::new();
        loop {
            let mut code = 0u32;
            for _ in 0..7 {
                code = (code << 1) | bit();
            }
            let sym = if code <= 0x17 {
                256 + code
            } else {
                code = (code << 1) | bit();
                if (0x30..=0xBF).contains(&code) {
                    code - 0x30
                } else if (0xC0..=0xC7).contains(&code) {
                    280 + code - 0xC0
                } else {
                    code = (code << 1) | bit();
                    assert!((0x190..=0x1FF).contains(&code), "bad code {code:#x}");
                    144 + code - 0x190
                }
            };
            match sym {
                0..=255 => out.push(sym as u8),
                256 => return out,
                _ => {
                    let li = (sym - 257) as usize;
                    let len = LEN_BASE[li] as usize + bits(LEN_EXTRA[li] as u32, &mut bit) as usize;
                    let mut dc = 0u32;
                    for _ in 0..5 {
                        dc = (dc << 1) | bit();
                    }
                    let di = dc as usize;
                    let dist = DIST_BASE[di] as usize + bits(DIST_EXTRA[di] as u32, &mut bit) as usize;
                    for _ in 0..len {
                        out.push(out[out.len() - dist]);
                    }
                }
            }
        }
    }

    #[test]
    fn deflate_round_trips() {
        // literals of every value, runs of every length up to > 258, row repeats
        let mut data: Vec<u8> = (0..=255u8).collect();
        let mut x = 12345u32;
        for run in 1..300usize {
            x = x.wrapping_mul(1103515245).wrapping_add(12345);
            let v = (x >> 16) as u8;
            data.extend(std::iter::repeat_n(v, run * 3));
            data.extend_from_slice(&[v, v.wrapping_add(1), 7]);
        }
        let row: Vec<u8> = data[..1000].to_vec();
        data.extend_from_slice(&row);
        assert_eq!(inflate_fixed(&deflate_fixed(&data, &[3, 1000])), data);
        assert_eq!(inflate_fixed(&deflate_fixed(&[], &[3])), Vec::<u8>::new());
        assert_eq!(adler32(b"Wikipedia"), 0x11E6_0398);
    }

    #[test]
    fn plot_is_a_png() {
        let c = vec![Curve {
            label: "refine: phase_volume_final".into(),
            points: vec![(0.5, 1e-2), (1.0, 3e-3), (4.0, 7e-4)],
        }];
        let p = work_precision("test", "wall time (s)", "error", &c);
        assert_eq!(&p[..8], b"\x89PNG\r\n\x1a\n");
        assert_eq!(&p[12..16], b"IHDR");
        assert!(p.len() < W * H / 4, "{} bytes", p.len());
        // the image data inflates to the filtered rows
        let n = u32::from_be_bytes(p[33..37].try_into().unwrap()) as usize;
        assert_eq!(&p[37..41], b"IDAT");
        let raw = inflate_fixed(&p[43..41 + n - 4]);
        assert_eq!(raw.len(), (W * 3 + 1) * H);
        assert_eq!(adler32(&raw).to_be_bytes(), p[41 + n - 4..41 + n]);
    }
}
