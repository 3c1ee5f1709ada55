"""Noisy rewrites of an instruction, for robustness: typos, lower case, politeness, no punctuation.

The plan does not change: a typo or a "could you please" never changes what the robot must do.
"""

from __future__ import annotations

import random
import string

POLITE_BEFORE = ("Please ", "Could you please ", "Would you kindly ", "Hey robot, ", "Can you ",
                 "I'd like you to ", "If you don't mind, ", "Robot, please ", "Kindly ")
POLITE_AFTER = (" Thanks!", " Thank you.", ", please.", " Thanks a lot!", " Cheers.", " Much appreciated.")


def typo(word: str, rng: random.Random) -> str:
    """One keyboard-style edit: drop, double, swap or replace a letter (words of 4+ letters)."""
    if len(word) < 4 or not word.isalpha():
        return word
    i = rng.randrange(1, len(word) - 1)
    kind = rng.randrange(4)
    if kind == 0:
        return word[:i] + word[i + 1 :]
    if kind == 1:
        return word[:i] + word[i] + word[i:]
    if kind == 2:
        return word[: i - 1] + word[i] + word[i - 1] + word[i + 1 :]
    return word[:i] + rng.choice(string.ascii_lowercase) + word[i + 1 :]


def add_typos(text: str, rng: random.Random, rate: float = 0.15) -> str:
    words = text.split(" ")
    out = [typo(w, rng) if rng.random() < rate else w for w in words]
    if out == words:  # at least one typo
        long_words = [i for i, w in enumerate(words) if len(w) >= 4 and w.isalpha()]
        if long_words:
            i = rng.choice(long_words)
            out[i] = typo(words[i], rng)
    return " ".join(out)


def polite(text: str, rng: random.Random) -> str:
    body = text.strip()
    if rng.random() < 0.6:
        body = rng.choice(POLITE_BEFORE) + body[:1].lower() + body[1:]
    if rng.random() < 0.6 or body == text.strip():
        body = body.rstrip(".!") + rng.choice(POLITE_AFTER)
    return body


def noisy(text: str, rng: random.Random) -> tuple[str, str]:
    """A rewrite and the name of what was done ("typo+lower", ...)."""
    kinds = []
    r = rng.random()
    if r < 0.45:
        text, kinds = add_typos(text, rng), ["typo"]
    if rng.random() < 0.35:
        text = polite(text, rng)
        kinds.append("polite")
    if rng.random() < 0.4 or not kinds:
        text = text.lower()
        kinds.append("lower")
    if rng.random() < 0.3:
        text = text.rstrip(".!? ")
        kinds.append("nopunct")
    return text, "+".join(kinds)
