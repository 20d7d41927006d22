"""Generic English the parser needs and no deployment should have to spell out:
fillers, determiners, household synonyms, the usual words for common enum
values, day words. Deployment names come from the world, never from here."""

from __future__ import annotations

FILLERS = frozenset("""uh um erm er hmm ok okay hey hi hello yo please pls plz thanks thank thx cheers kindly
just quickly real quick maybe perhaps actually basically oh well so alright right sir buddy mate dear
ugh phew whew wow oops gosh jeez argh meh yikes sigh brr brrr""".split())

#: Set phrases that carry no request ("what is MQTT, *in a nutshell*?"); dropped like fillers.
FILLER_PHRASES: tuple[tuple[str, ...], ...] = tuple(tuple(p.split()) for p in (
    "in a nutshell", "in short", "in brief", "in a word", "by the way", "to be honest", "if you don't mind",
    "if you do not mind", "if you can", "if you could", "if possible", "when you get a chance",
    "when you have a moment", "when you get a sec", "when you get a second", "when you can", "for me", "for us",
    "real quick", "would you be so kind as to", "be so kind as to", "do me a favour and", "do me a favor and",
    "i was wondering if you could", "i wonder if you could", "before anything else", "first of all",
    "first things first",
    # Degree words of a relative request ("a touch brighter"): the comparative says it all.
    "just a touch", "a touch", "a tad", "a smidge", "a smidgen", "a notch", "a hair", "a wee bit", "a little bit",
    "ever so slightly", "slightly", "somewhat"))


#: People a request is for or about ("grandma's pills", "for grandpa"): not things to act on.
PEOPLE = frozenset("""grandma grandpa granny gran grandad grandmother grandfather mom mum mother dad father
son daughter kid kids child children baby wife husband partner brother sister aunt uncle nana papa guest
guests neighbour neighbor neighbours neighbors friend friends""".split())


def drop_filler_phrases(toks: list[str]) -> list[str]:
    """The tokens without any of :data:`FILLER_PHRASES`."""
    out: list[str] = []
    i = 0
    while i < len(toks):
        for phrase in FILLER_PHRASES:
            if tuple(toks[i:i + len(phrase)]) == phrase:
                i += len(phrase)
                break
        else:
            out.append(toks[i])
            i += 1
    return out


DETERMINERS = frozenset("the a an my our your his her their this that these those some any its".split())

PRONOUNS_OBJECT = frozenset("it them those these both one ones".split())

#: Household words -> a word the world or the embedding knows better. Generic, not deployment names.
SYNONYMS: dict[str, str] = {
    "couch": "sofa", "settee": "sofa", "lounge": "living room", "sitting room": "living room",
    "family room": "living room", "den": "living room", "front door": "entrance", "entryway": "entrance",
    "entry": "entrance", "foyer": "entrance", "hallway": "entrance", "hall": "entrance", "doorway": "entrance",
    "mug": "cup", "telly remote": "remote", "tv remote": "remote", "clicker": "remote", "telly": "tv",
    "ac": "air conditioner", "a/c": "air conditioner", "a c": "air conditioner", "aircon": "air conditioner",
    "air con": "air conditioner", "air conditioning": "air conditioner", "aircondition": "air conditioner",
    "pill box": "pillbox", "pills": "pillbox", "medicine box": "pillbox", "medication box": "pillbox",
    "pill case": "pillbox", "pill organizer": "pillbox", "water bottle": "bottle", "novel": "book",
    "boiler": "water heater", "hot water": "water heater", "desk lamp": "reading desk light",
    "reading lamp": "reading desk light", "desk light": "reading desk light", "reading light": "reading desk light",
    "lamp": "light", "lights": "light", "lamps": "light", "speaker": "audio player", "stereo": "audio player",
    "music player": "audio player", "counter": "kitchen counter", "countertop": "kitchen counter",
    "work station": "manipulation station", "workstation": "manipulation station", "arm station": "manipulation station",
    "robot arm station": "manipulation station", "corner": "corner area", "bin": "basket",
    "brolly": "umbrella", "desk": "table", "house": "home mode", "parasol": "umbrella", "house mode": "home mode", "hot water heater": "water heater",
}

#: Words and phrases that name common enum values of device skills.
ENUM_WORDS: dict[str, tuple[str, ...]] = {
    "on": ("turn on", "switch on", "power on", "put on", "start", "on", "turn it on", "light up", "activate",
           "flip on", "flick on", "flip it on", "flick it on", "get going", "fire up"),
    "off": ("turn off", "switch off", "power off", "shut off", "shut down", "kill", "off", "cut", "deactivate",
            "shut"),
    "toggle": ("toggle", "flip"),
    "brighten": ("brighten", "brighter", "turn up", "raise", "increase", "more light", "lighter", "bump up",
                 "crank up", "bring up", "bring it up", "up"),
    "dim": ("dim", "dimmer", "darker", "turn down", "lower", "decrease", "reduce", "less bright", "tone down",
            "bring down", "bring it down", "take it down", "knock it down", "down"),
    "cool": ("cool", "cooling", "cooler", "chill", "colder", "cold air"),
    "heat": ("heat", "heating", "heater", "warm", "warmer", "warm up", "hotter"),
    "auto": ("auto", "automatic", "automatically"),
    "dry": ("dry", "dehumidify", "dehumidifier", "dehumidifying", "humid", "dry mode", "damp", "muggy", "sticky"),
    "fan_only": ("fan only", "just the fan", "only the fan", "fan mode", "only fan", "just fan", "run the fan",
                 "just run the fan"),
    "play": ("play", "put on", "start playing", "stream", "listen", "hear"),
    "pause": ("pause", "hold"),
    "resume": ("resume", "continue", "unpause", "carry on", "keep playing"),
    "stop": ("stop", "end", "silence", "quiet", "kill", "turn off", "switch off", "shut off", "enough"),
    "set_volume": ("volume", "louder", "quieter", "softer", "turn down the volume", "lower the volume",
                   "raise the volume", "turn up the volume"),
    "list": ("list", "read", "show", "what's on", "what is on", "what do i need", "check", "tell"),
    "add": ("add", "put", "write", "include", "need", "buy", "get more", "out of", "ran out", "run out"),
    "remove": ("remove", "delete", "take off", "cross off", "strike", "drop", "no longer need", "don't need",
               "scratch", "off", "from"),
    "low": ("low", "lowest", "gentle", "slow", "quiet", "minimum"),
    "medium": ("medium", "mid", "middle", "moderate", "normal"),
    "high": ("high", "max", "maximum", "strong", "fast", "highest", "full blast", "full power", "flat out"),
    "set": ("set", "change", "adjust", "make"),
}

DAY_WORDS = ("today", "tomorrow", "tonight", "this morning", "this afternoon", "this evening", "now")

#: Prepositions that mark the role of a place or container mention.
SOURCE_PREPS = ("from", "off", "out of", "off of", "away from", "sitting on", "on top of")
TARGET_PREPS = ("into", "onto", "in to", "on to", "in", "on", "to", "inside", "over to", "toward", "towards",
                "back to", "back in", "back on", "back into", "onto the top of", "on top of")
