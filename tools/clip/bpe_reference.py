#!/usr/bin/python3
"""Stdlib-only reference of openai/CLIP's SimpleTokenizer, for cross-checking the C++ one.

Written from the algorithm description (clip-notes.md): string symbols, a dict of ranks, the
min-rank pair merged left to right, Python's own html.unescape / str.lower / str.isspace, and
the split regex emulated with unicodedata categories (Python's re has no \\p{L}).
ftfy is approximated exactly as the C++ side documents (curly quotes, fullwidth ASCII).
"""
import gzip
import html
import json
import re
import sys
import unicodedata


def bytes_to_unicode():
    bs = list(range(ord("!"), ord("~") + 1)) + list(range(0xA1, 0xAC + 1)) + \
        list(range(0xAE, 0xFF + 1))
    cs = bs[:]
    n = 0
    for b in range(256):
        if b not in bs:
            bs.append(b)
            cs.append(256 + n)
            n += 1
    return dict(zip(bs, [chr(c) for c in cs]))


def ftfy_subset(text):
    out = []
    for ch in text:
        c = ord(ch)
        if c == 0x2BC or 0x2018 <= c <= 0x201B:
            ch = "'"
        elif 0x201C <= c <= 0x201F:
            ch = '"'
        elif 0xFF01 <= c <= 0xFF5E:
            ch = chr(c - 0xFEE0)
        out.append(ch)
    return "".join(out)


def clean(text):
    text = ftfy_subset(text)
    text = html.unescape(html.unescape(text))
    text = text.strip()
    text = re.sub(r"\s+", " ", text)
    return text.strip().lower()


def is_pcre_space(ch):
    # PCRE2 UCP \s: Z categories plus \t \n \v \f \r.
    return unicodedata.category(ch).startswith("Z") or ch in "\t\n\x0b\x0c\r"


def is_letter(ch):
    return unicodedata.category(ch).startswith("L")


def is_number(ch):
    return unicodedata.category(ch).startswith("N")


CONTRACTIONS = ["'s", "'t", "'re", "'ve", "'m", "'ll", "'d"]


def caseless_eq(a, b):
    # Enough for the contraction letters: PCRE2 caseless also matches U+017F (long s) to s.
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        if x == y or x.lower() == y or (y == "s" and x in "S\u017f"):
            continue
        return False
    return True


def split(text):
    out = []
    i = 0
    n = len(text)
    while i < n:
        matched = None
        for special in ("<|startoftext|>", "<|endoftext|>"):
            if caseless_eq(text[i:i + len(special)], special):
                matched = text[i:i + len(special)]
                break
        if matched is None:
            for c in CONTRACTIONS:
                if caseless_eq(text[i:i + len(c)], c):
                    matched = text[i:i + len(c)]
                    break
        if matched is None:
            ch = text[i]
            if is_letter(ch):
                j = i
                while j < n and is_letter(text[j]):
                    j += 1
                matched = text[i:j]
            elif is_number(ch):
                matched = ch
            elif not is_pcre_space(ch):
                j = i
                while j < n and not (is_pcre_space(text[j]) or is_letter(text[j]) or
                                     is_number(text[j])):
                    j += 1
                matched = text[i:j]
        if matched is None:
            i += 1
        else:
            out.append(matched)
            i += len(matched)
    return out


class Ref:
    def __init__(self, merges_text):
        lines = merges_text.split("\n")
        merges = lines[1:49152 - 256 - 2 + 1]
        if merges and merges[-1] == "":
            merges = merges[:-1]
        merges = [tuple(m.split(" ")) for m in merges]
        self.b2u = bytes_to_unicode()
        self.u2b = {v: k for k, v in self.b2u.items()}
        vocab = list(self.b2u.values())
        vocab = vocab + [v + "</w>" for v in vocab]
        vocab += ["".join(m) for m in merges]
        vocab += ["<|startoftext|>", "<|endoftext|>"]
        self.vocab = vocab
        self.encoder = dict(zip(vocab, range(len(vocab))))
        self.ranks = dict(zip(merges, range(len(merges))))

    def bpe(self, token):
        if token in ("<|startoftext|>", "<|endoftext|>"):
            return [token]
        word = list(token[:-1]) + [token[-1] + "</w>"]
        while len(word) > 1:
            pairs = set(zip(word, word[1:]))
            best = min(pairs, key=lambda p: self.ranks.get(p, float("inf")))
            if best not in self.ranks:
                break
            new = []
            i = 0
            while i < len(word):
                if i + 1 < len(word) and word[i] == best[0] and word[i + 1] == best[1]:
                    new.append(best[0] + best[1])
                    i += 2
                else:
                    new.append(word[i])
                    i += 1
            word = new
        return word

    def encode(self, text):
        ids = []
        for tok in split(clean(text)):
            enc = "".join(self.b2u[b] for b in tok.encode("utf-8"))
            ids += [self.encoder[s] for s in self.bpe(enc)]
        return ids

    def decode(self, ids):
        text = "".join(self.vocab[i] for i in ids)
        raw = bytearray(self.u2b[c] for c in text)
        return raw.decode("utf-8", errors="replace").replace("</w>", " ")


def load(path):
    with gzip.open(path) as f:
        return Ref(f.read().decode("utf-8"))


if __name__ == "__main__":
    # stdin: JSON list of phrases; stdout: JSON list of [phrase, ids]
    ref = load(sys.argv[1])
    phrases = json.load(sys.stdin)
    json.dump([[p, ref.encode(p)] for p in phrases], sys.stdout, ensure_ascii=False)
