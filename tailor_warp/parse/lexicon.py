"""The words the rules parser knows, and what each one means in AvatarSpec terms.

Plain tables, so a reader can check (and a user can extend) the vocabulary in one place. Keys are
lower-case phrases as they appear in prompts after ``tokens.normalize`` (hyphens kept, so
``"t-shirt"`` and ``"knee-length"`` are one word each); multi-word keys match whole words.
"""

from __future__ import annotations


def _each(words: tuple[str, ...], blend: dict[str, float]) -> dict[str, dict[str, float]]:
    """``blend`` under each of ``words``, a dict of its own per word (dict.fromkeys would share
    one dict, so changing one word's blend would change them all)."""
    return {word: dict(blend) for word in words}


# --- body -----------------------------------------------------------------------------------

# Anny's convention: gender 0 is male, 1 is female.
GENDER_WORDS: dict[str, float] = {
    **dict.fromkeys(
        ("woman", "women", "female", "girl", "lady", "she", "her", "mother", "mom", "mum", "grandmother",
         "grandma", "granny", "wife", "daughter", "sister", "aunt", "actress", "businesswoman",
         "policewoman", "schoolgirl", "gal", "feminine", "ballerina", "queen", "princess", "bride",
         "nun", "waitress", "heroine"),
        1.0,
    ),
    **dict.fromkeys(
        ("man", "men", "male", "boy", "guy", "gentleman", "he", "his", "him", "father", "dad", "grandfather",
         "grandpa", "husband", "son", "brother", "uncle", "actor", "businessman", "policeman", "schoolboy",
         "masculine", "king", "prince", "groom", "monk", "waiter", "hero", "dude", "lad", "bloke"),
        0.0,
    ),
    **dict.fromkeys(("androgynous", "non-binary", "nonbinary"), 0.5),
}

# Nouns that name the person; a phrase holding one describes the body.
PERSON_WORDS: frozenset[str] = frozenset(
    {w for w, g in GENDER_WORDS.items() if w not in {"she", "her", "he", "his", "him", "feminine", "masculine"}}
    | {"person", "people", "human", "adult", "child", "kid", "toddler", "teenager", "teen", "student",
       "athlete", "model", "character", "someone", "individual", "baby", "senior", "retiree", "youth",
       "astronaut", "dancer", "runner", "worker", "nurse", "doctor", "teacher", "farmer", "soldier",
       "chef", "artist", "musician", "grandparent", "bodybuilder", "figure", "avatar"}
)

# Age words and the age in years they suggest.
AGE_WORDS: dict[str, float] = {
    "baby": 1.5, "infant": 1.0, "toddler": 3.0, "child": 8.0, "kid": 8.0, "little": 7.0,
    "schoolboy": 10.0, "schoolgirl": 10.0, "boy": 10.0, "girl": 10.0,
    "teenager": 15.0, "teen": 15.0, "teenage": 15.0, "adolescent": 14.0,
    "young": 24.0, "youthful": 24.0, "student": 21.0,
    "middle-aged": 48.0, "mature": 50.0, "older": 65.0, "elder": 75.0,
    "old": 72.0, "elderly": 78.0, "senior": 70.0, "aged": 72.0, "retired": 68.0, "retiree": 68.0,
    "grandmother": 70.0, "grandfather": 70.0, "grandma": 72.0, "grandpa": 72.0, "granny": 75.0,
    "grandparent": 70.0,
}
# "young woman" is an adult: a person noun after "young" keeps the adult reading of "girl"/"boy".
DECADE_WORDS: dict[str, float] = {
    "teens": 15.0, "twenties": 25.0, "thirties": 35.0, "forties": 45.0, "fifties": 55.0,
    "sixties": 65.0, "seventies": 75.0, "eighties": 85.0, "nineties": 93.0,
}
DECADE_MODIFIERS: dict[str, float] = {"early": -3.0, "mid": 0.0, "late": 3.5}

# Build words -> phenotype values (Anny, [0, 1]; 0.5 is the model's average).
BUILD_WORDS: dict[str, dict[str, float]] = {
    "slim": {"weight": 0.3},
    "slender": {"weight": 0.28},
    "thin": {"weight": 0.22},
    "skinny": {"weight": 0.15, "muscle": 0.35},
    "frail": {"weight": 0.25, "muscle": 0.25},
    "gaunt": {"weight": 0.18},
    "lean": {"weight": 0.3, "muscle": 0.6},
    "lanky": {"weight": 0.25, "height": 0.75},
    "wiry": {"weight": 0.25, "muscle": 0.6},
    "petite": {"height": 0.2, "weight": 0.35},
    "athletic": {"muscle": 0.75, "weight": 0.42},
    "fit": {"muscle": 0.65, "weight": 0.42},
    "toned": {"muscle": 0.68, "weight": 0.42},
    "sporty": {"muscle": 0.68, "weight": 0.42},
    "muscular": {"muscle": 0.92, "weight": 0.6},
    "buff": {"muscle": 0.9, "weight": 0.6},
    "brawny": {"muscle": 0.88, "weight": 0.65},
    "bodybuilder": {"muscle": 1.0, "weight": 0.65},
    "heavy": {"weight": 0.82},
    "heavyset": {"weight": 0.82},
    "overweight": {"weight": 0.88},
    "obese": {"weight": 1.0},
    "fat": {"weight": 0.9},
    "chubby": {"weight": 0.75},
    "plump": {"weight": 0.75},
    "stout": {"weight": 0.78, "height": 0.35},
    "stocky": {"weight": 0.72, "muscle": 0.62, "height": 0.35},
    "curvy": {"weight": 0.65},
    "plus-size": {"weight": 0.85},
    "large": {"weight": 0.75},
    "big": {"weight": 0.75},
    "broad": {"muscle": 0.7, "weight": 0.6},
    "average": {"weight": 0.5, "muscle": 0.5},
    "tall": {"height": 0.82},
    "towering": {"height": 0.95},
    "short": {"height": 0.2},
    "tiny": {"height": 0.15, "weight": 0.3},
    "small": {"height": 0.3},
}
# Intensifiers scale a build word's distance from the average.
INTENSIFIERS: dict[str, float] = {
    "very": 1.4, "extremely": 1.7, "really": 1.3, "quite": 1.15, "rather": 1.1, "super": 1.5,
    "slightly": 0.5, "somewhat": 0.6, "a bit": 0.5, "bit": 0.5, "fairly": 0.8,
}

# Ethnicity words -> Anny's african/asian/caucasian blend. Anny has only these three axes, so
# other origins are approximated as blends of them; the parser warns when it does that.
ETHNICITY_WORDS: dict[str, dict[str, float]] = {
    **_each(
        ("african", "black", "african-american", "nigerian", "kenyan", "ghanaian", "ethiopian", "somali",
         "senegalese", "congolese", "jamaican", "haitian", "sudanese"),
        {"african": 1.0},
    ),
    **_each(
        ("asian", "east-asian", "chinese", "japanese", "korean", "vietnamese", "thai", "filipino",
         "mongolian", "taiwanese", "indonesian", "malaysian", "cambodian"),
        {"asian": 1.0},
    ),
    **_each(
        ("caucasian", "white", "european", "scandinavian", "german", "french", "italian", "irish",
         "english", "british", "russian", "polish", "swedish", "norwegian", "dutch", "spanish", "greek",
         "nordic", "slavic"),
        {"caucasian": 1.0},
    ),
}
# Approximations: origins Anny has no axis for, as blends of the three it has.
ETHNICITY_BLENDS: dict[str, dict[str, float]] = {
    **_each(("indian", "south-asian", "pakistani", "bangladeshi", "sri-lankan", "nepali"),
                    {"caucasian": 0.55, "asian": 0.3, "african": 0.15}),
    **_each(("hispanic", "latino", "latina", "latinx", "mexican", "brazilian", "colombian",
                     "peruvian", "puerto-rican"),
                    {"caucasian": 0.6, "asian": 0.2, "african": 0.2}),
    **_each(("middle-eastern", "arab", "arabic", "persian", "iranian", "turkish", "egyptian",
                     "moroccan", "lebanese"),
                    {"caucasian": 0.85, "african": 0.1, "asian": 0.05}),
    **_each(("native-american", "indigenous", "inuit", "polynesian", "hawaiian", "samoan", "maori"),
                    {"asian": 0.55, "caucasian": 0.3, "african": 0.15}),
    **_each(("mixed-race", "biracial", "multiracial", "mixed"),
                    {"african": 1 / 3, "asian": 1 / 3, "caucasian": 1 / 3}),
}

# --- hair -----------------------------------------------------------------------------------

# Words -> (style, length); None leaves that part to other words or the default.
HAIR_STYLE_WORDS: dict[str, tuple[str | None, str | None]] = {
    "bald": ("bald", "bald"), "shaved": ("buzz", "buzz"), "shaven": ("buzz", "buzz"),
    "buzz": ("buzz", "buzz"), "buzzcut": ("buzz", "buzz"), "buzz-cut": ("buzz", "buzz"),
    "crew-cut": ("buzz", "buzz"), "crewcut": ("buzz", "buzz"),
    "straight": ("straight", None), "sleek": ("straight", None),
    "wavy": ("wavy", None), "waves": ("wavy", None),
    "curly": ("curly", None), "curls": ("curly", None), "ringlets": ("curly", None),
    "afro": ("afro", "short"), "coily": ("afro", None), "kinky": ("afro", None),
    "bob": ("bob", "chin"), "bobbed": ("bob", "chin"),
    "pixie": ("pixie", "short"), "pixie-cut": ("pixie", "short"),
    "ponytail": ("ponytail", "long"), "pony": ("ponytail", "long"),
    "bun": ("bun", "long"), "top-knot": ("bun", "long"), "topknot": ("bun", "long"),
    "braid": ("braids", "long"), "braids": ("braids", "long"), "braided": ("braids", "long"),
    "plaits": ("braids", "long"), "cornrows": ("braids", "short"),
    "dreadlocks": ("dreadlocks", "long"), "dreads": ("dreadlocks", "long"), "locs": ("dreadlocks", "long"),
    "mohawk": ("mohawk", "short"),
    "crop": ("short", "short"), "undercut": ("short", "short"),
}
HAIR_LENGTH_WORDS: dict[str, str] = {
    "short": "short", "cropped": "short", "chin-length": "chin", "jaw-length": "chin",
    "shoulder-length": "shoulder", "medium-length": "shoulder", "mid-length": "shoulder", "medium": "shoulder",
    "long": "long", "flowing": "long", "waist-length": "very-long", "very-long": "very-long",
}
FACIAL_HAIR_WORDS: dict[str, str] = {
    "stubble": "stubble", "five-o'clock": "stubble", "unshaven": "stubble",
    "moustache": "moustache", "mustache": "moustache", "handlebar": "moustache",
    "goatee": "goatee",
    "beard": "beard", "bearded": "beard",
    "full-beard": "full-beard", "long-beard": "full-beard", "bushy": "full-beard",
    "clean-shaven": "none",
}
HAIR_NOUNS: frozenset[str] = frozenset(
    {"hair", "haired", "hairstyle", "haircut", "locks", "mane", "curls", "braids", "ponytail", "bun", "beard",
     "moustache", "mustache", "goatee", "stubble"}
)
HAIR_COLOR_WORDS: dict[str, tuple[float, float, float]] = {
    "black": (0.05, 0.04, 0.04), "jet-black": (0.03, 0.03, 0.03), "dark": (0.1, 0.07, 0.05),
    "brunette": (0.25, 0.15, 0.08), "brown": (0.3, 0.19, 0.1), "dark-brown": (0.16, 0.1, 0.06),
    "light-brown": (0.5, 0.35, 0.2), "chestnut": (0.45, 0.24, 0.12), "auburn": (0.55, 0.22, 0.1),
    "red": (0.65, 0.3, 0.15), "ginger": (0.72, 0.33, 0.12), "redhead": (0.65, 0.3, 0.15),
    "copper": (0.72, 0.38, 0.18),
    "blonde": (0.86, 0.73, 0.46), "blond": (0.86, 0.73, 0.46), "golden": (0.85, 0.65, 0.3),
    "dirty-blonde": (0.7, 0.58, 0.38), "strawberry-blonde": (0.85, 0.55, 0.38),
    "platinum": (0.93, 0.9, 0.82), "platinum-blonde": (0.93, 0.9, 0.82),
    "grey": (0.6, 0.6, 0.6), "gray": (0.6, 0.6, 0.6), "silver": (0.78, 0.78, 0.8), "white": (0.92, 0.92, 0.9),
    "salt-and-pepper": (0.45, 0.44, 0.43),
}
# Style words that name a haircut on their own ("a bob", "in a ponytail"); the others
# ("curly", "straight") describe hair only next to a hair noun.
HAIR_TEXTURE_WORDS: frozenset[str] = frozenset({"straight", "sleek", "wavy", "waves", "curly", "coily", "kinky", "crop"})
HAIRCUT_WORDS: frozenset[str] = frozenset(HAIR_STYLE_WORDS) - HAIR_TEXTURE_WORDS
# Hair words that also name a colour phrase ("blonde woman", "redhead").
HAIR_COLOR_NOUNS: frozenset[str] = frozenset({"blonde", "blond", "brunette", "redhead"})

# --- garments -------------------------------------------------------------------------------

# Garment nouns -> (category, canonical words added to the template query). The canonical words
# are what the template descriptions use, so "joggers" finds the trousers template.
GARMENT_NOUNS: dict[str, tuple[str, str]] = {
    # upper
    "t-shirt": ("upper", "t-shirt tee"), "tshirt": ("upper", "t-shirt tee"), "tee": ("upper", "t-shirt tee"),
    "tee-shirt": ("upper", "t-shirt tee"), "polo": ("upper", "t-shirt short-sleeve"),
    "top": ("upper", "top"), "crop-top": ("upper", "top"), "jersey": ("upper", "t-shirt"),
    "shirt": ("upper", "shirt"), "blouse": ("upper", "blouse"), "button-up": ("upper", "button-up shirt"),
    "button-down": ("upper", "button-up shirt"), "dress-shirt": ("upper", "button-up shirt long-sleeve"),
    "longsleeve": ("upper", "long-sleeve"), "turtleneck": ("upper", "long-sleeve top"),
    "tank": ("upper", "tank top"), "tank-top": ("upper", "tank top"), "tanktop": ("upper", "tank top"),
    "camisole": ("upper", "camisole"), "cami": ("upper", "camisole"), "singlet": ("upper", "singlet"),
    "vest": ("upper", "vest top"), "halter": ("upper", "sleeveless top"), "bralette": ("upper", "camisole"),
    "hoodie": ("upper", "hoodie"), "hoody": ("upper", "hoodie"), "sweatshirt": ("upper", "sweatshirt"),
    "sweater": ("upper", "pullover jumper"), "jumper": ("upper", "pullover jumper"),
    "pullover": ("upper", "pullover"), "cardigan": ("upper", "long-sleeve jumper"),
    "raincoat": ("upper", "long-sleeve"), "trenchcoat": ("upper", "long-sleeve"), "overcoat": ("upper", "long-sleeve"),
    "anorak": ("upper", "hoodie long-sleeve"), "puffer": ("upper", "long-sleeve"), "peacoat": ("upper", "long-sleeve"),
    "jacket": ("upper", "long-sleeve"), "blazer": ("upper", "long-sleeve"), "coat": ("upper", "long-sleeve"),
    "windbreaker": ("upper", "long-sleeve"), "parka": ("upper", "hoodie long-sleeve"),
    "tunic": ("upper", "long-sleeve top"), "kurta": ("upper", "long-sleeve top"),
    # lower
    "trousers": ("lower", "trousers"), "pants": ("lower", "pants trousers"), "jeans": ("lower", "jeans trousers"),
    "slacks": ("lower", "slacks trousers"), "joggers": ("lower", "joggers trousers"),
    "sweatpants": ("lower", "joggers trousers"), "trackpants": ("lower", "joggers trousers"),
    "chinos": ("lower", "chinos trousers"), "leggings": ("lower", "trousers"), "cargo": ("lower", "trousers"),
    "cargos": ("lower", "trousers"), "khakis": ("lower", "chinos trousers"), "capris": ("lower", "trousers"),
    "culottes": ("lower", "trousers"), "dungarees": ("full", "overalls"),
    "shorts": ("lower", "shorts"), "bermudas": ("lower", "shorts"), "hotpants": ("lower", "shorts"),
    "skirt": ("lower", "skirt"), "miniskirt": ("lower", "mini skirt"), "mini-skirt": ("lower", "mini skirt"),
    "skort": ("lower", "skirt"), "kilt": ("lower", "skirt"), "sarong": ("lower", "skirt"),
    "tutu": ("lower", "full skirt flare"),
    # full
    "dress": ("full", "dress"), "sundress": ("full", "sundress dress"), "gown": ("full", "gown dress"),
    "frock": ("full", "dress"), "minidress": ("full", "dress"), "maxi-dress": ("full", "maxi dress"),
    "shirtdress": ("full", "dress"), "sheath": ("full", "sheath dress"), "bodycon": ("full", "bodycon dress"),
    "robe": ("full", "gown dress"), "kaftan": ("full", "gown dress"), "caftan": ("full", "gown dress"),
    "qipao": ("full", "sheath dress"), "cheongsam": ("full", "sheath dress"), "sari": ("full", "gown dress"),
    "jumpsuit": ("full", "jumpsuit"), "overalls": ("full", "overalls"), "boilersuit": ("full", "boiler suit"),
    "boiler-suit": ("full", "boiler suit"), "romper": ("full", "romper"), "playsuit": ("full", "romper"),
    "onesie": ("full", "jumpsuit"), "coveralls": ("full", "overalls boiler suit"),
    "unitard": ("full", "jumpsuit"), "catsuit": ("full", "jumpsuit"), "bodysuit": ("full", "jumpsuit"),
    "kimono": ("full", "gown robe dress"), "yukata": ("full", "gown robe dress"), "hanbok": ("full", "gown dress"),
    "armor": ("full", "jumpsuit one piece"), "armour": ("full", "jumpsuit one piece"),
    "swimsuit": ("full", "jumpsuit one piece"), "leotard": ("full", "jumpsuit one piece"),
    "poncho": ("upper", "pullover hoodie"), "cape": ("upper", "pullover hoodie"), "shawl": ("upper", "pullover"),
    # two-word names, as the tokenizer joins them
    "sweat-pants": ("lower", "joggers trousers"), "track-pants": ("lower", "joggers trousers"),
    "hot-pants": ("lower", "shorts"), "polo-shirt": ("upper", "t-shirt short-sleeve"),
}
# Nouns that name a whole outfit: one mention, two garments.
OUTFIT_NOUNS: dict[str, tuple[tuple[str, str], ...]] = {
    **dict.fromkeys(("suit", "pantsuit", "tuxedo", "tux"), (("upper", "long-sleeve shirt"), ("lower", "trousers slacks"))),
    "tracksuit": (("upper", "sweatshirt"), ("lower", "joggers trousers")),
    **dict.fromkeys(("pyjamas", "pajamas"), (("upper", "long-sleeve shirt"), ("lower", "trousers"))),
    "scrubs": (("upper", "t-shirt short-sleeve"), ("lower", "trousers")),
    "uniform": (("upper", "long-sleeve shirt"), ("lower", "trousers")),
}
# Things people wear that no template models; their phrases are dropped with a warning.
ACCESSORY_NOUNS: frozenset[str] = frozenset(
    {"shoes", "shoe", "sneakers", "trainers", "boots", "heels", "sandals", "loafers", "flats", "slippers", "hat",
     "cap", "beanie", "scarf", "glasses", "sunglasses", "spectacles", "bag", "handbag", "backpack", "purse",
     "necklace", "earrings", "bracelet", "ring", "gloves", "socks", "tie", "bowtie", "watch", "headband",
     "belt", "stockings", "tights", "helmet", "mask", "jewelry", "jewellery", "umbrella"}
)
# Words that place a phrase in the body description.
BODY_WORDS: frozenset[str] = frozenset(
    {"eyes", "eye", "skin", "face", "build", "frame", "body", "figure", "shoulders", "height", "tall", "years",
     "year", "old", "aged", "age", "complexion", "freckles", "smile", "beard", "moustache", "mustache",
     "stubble", "goatee", "cheekbones", "arms", "physique", "muscles", "tattoos", "tattoo", "weighs", "weighing"}
)
# Words that, after a garment noun, still describe it ("with three-quarter sleeves").
GARMENT_PART_WORDS: frozenset[str] = frozenset(
    {"sleeve", "sleeves", "sleeved", "hem", "hemline", "neckline", "neck", "collar", "hood", "pockets", "pocket",
     "buttons", "zipper", "zip", "waistband", "cuffs", "cuff", "straps", "strap", "slit", "pleats", "ruffles",
     "print", "pattern", "logo", "trim", "belt", "lace", "embroidery", "embroidered", "fabric", "length",
     "longer", "shorter", "looser", "tighter", "floor", "knee", "knees", "ankle", "ankles", "calf", "thigh",
     "waist", "hip", "hips", "fit", "cut", "legs", "leg", "stripes", "dots", "flowers", "checks", "bodice"}
)

# --- colours (sRGB in [0, 1]) ----------------------------------------------------------------

COLORS: dict[str, tuple[float, float, float]] = {
    "black": (0.0, 0.0, 0.0), "white": (1.0, 1.0, 1.0), "grey": (0.5, 0.5, 0.5), "gray": (0.5, 0.5, 0.5),
    "charcoal": (0.21, 0.27, 0.31), "silver": (0.75, 0.75, 0.75), "red": (0.85, 0.1, 0.1),
    "crimson": (0.86, 0.08, 0.24), "scarlet": (1.0, 0.14, 0.0), "maroon": (0.5, 0.0, 0.0),
    "burgundy": (0.5, 0.0, 0.13), "wine": (0.45, 0.18, 0.22), "pink": (1.0, 0.75, 0.8),
    "hot-pink": (1.0, 0.41, 0.71), "fuchsia": (1.0, 0.0, 1.0), "magenta": (1.0, 0.0, 1.0),
    "rose": (1.0, 0.5, 0.6), "blush": (0.87, 0.69, 0.69), "coral": (1.0, 0.5, 0.31), "salmon": (0.98, 0.5, 0.45),
    "orange": (1.0, 0.55, 0.0), "peach": (1.0, 0.8, 0.64), "rust": (0.72, 0.25, 0.05),
    "yellow": (1.0, 0.9, 0.0), "mustard": (0.88, 0.68, 0.16), "gold": (1.0, 0.84, 0.0),
    "golden": (0.85, 0.65, 0.13), "lemon": (1.0, 0.97, 0.0),
    "green": (0.0, 0.6, 0.2), "olive": (0.5, 0.5, 0.0), "khaki": (0.76, 0.69, 0.5), "lime": (0.2, 0.8, 0.2),
    "mint": (0.6, 1.0, 0.8), "emerald": (0.31, 0.78, 0.47), "forest-green": (0.13, 0.55, 0.13),
    "sage": (0.7, 0.75, 0.6), "teal": (0.0, 0.5, 0.5), "turquoise": (0.25, 0.88, 0.82),
    "cyan": (0.0, 1.0, 1.0), "aqua": (0.0, 1.0, 1.0),
    "blue": (0.1, 0.3, 0.85), "navy": (0.0, 0.0, 0.5), "navy-blue": (0.0, 0.0, 0.5),
    "royal-blue": (0.25, 0.41, 0.88), "sky-blue": (0.53, 0.81, 0.92), "baby-blue": (0.54, 0.81, 0.94),
    "light-blue": (0.68, 0.85, 0.9), "cobalt": (0.0, 0.28, 0.67), "denim-blue": (0.08, 0.38, 0.74),
    "indigo": (0.29, 0.0, 0.51), "purple": (0.5, 0.0, 0.5), "violet": (0.93, 0.51, 0.93),
    "lavender": (0.9, 0.9, 0.98), "lilac": (0.78, 0.64, 0.78), "plum": (0.56, 0.27, 0.52),
    "mauve": (0.88, 0.69, 1.0), "brown": (0.55, 0.27, 0.07), "chocolate": (0.48, 0.25, 0.1),
    "tan": (0.82, 0.71, 0.55), "beige": (0.96, 0.96, 0.86), "camel": (0.76, 0.6, 0.42),
    "cream": (1.0, 0.99, 0.82), "ivory": (1.0, 1.0, 0.94), "off-white": (0.96, 0.95, 0.9),
    "taupe": (0.55, 0.5, 0.45), "sand": (0.76, 0.7, 0.5), "nude": (0.89, 0.74, 0.64),
}
COLOR_MODIFIERS: frozenset[str] = frozenset({"light", "pale", "pastel", "dark", "deep", "bright", "dusty", "neon"})
# Colour words that are also other words ("rose" as a flower, "wine", "gold" as a material) only
# count as colours right before a garment noun or another colour.
AMBIGUOUS_COLORS: frozenset[str] = frozenset({"rose", "wine", "sand", "lime", "lemon", "plum", "nude", "rust", "gold", "silver", "olive", "tan", "cream", "orange", "peach", "chocolate", "mint", "sage", "camel", "blush"})

# --- patterns, materials, fit ----------------------------------------------------------------

PATTERN_WORDS: dict[str, str] = {
    "solid": "solid", "plain": "solid", "monochrome": "solid",
    "striped": "striped", "stripes": "striped", "stripe": "striped", "stripy": "striped",
    "pinstripe": "striped", "pinstriped": "striped", "breton": "striped",
    "plaid": "plaid", "tartan": "plaid", "checked": "plaid", "check": "plaid", "checkered": "plaid",
    "chequered": "plaid", "gingham": "plaid", "houndstooth": "plaid",
    "polka-dot": "polka-dot", "polka": "polka-dot", "dotted": "polka-dot",
    "dots": "polka-dot", "spotted": "polka-dot", "spots": "polka-dot",
    "floral": "floral", "flowered": "floral", "flowery": "floral", "flowers": "floral", "flower": "floral",
    "botanical": "floral", "denim": "denim",
}
MATERIAL_WORDS: dict[str, str] = {
    "cotton": "cotton", "linen": "cotton", "jersey": "cotton", "polyester": "cotton", "canvas": "cotton",
    "chambray": "cotton", "poplin": "cotton", "flannel": "cotton", "corduroy": "cotton", "twill": "cotton",
    "denim": "denim", "jean": "denim", "jeans": "denim",
    "silk": "silk", "silky": "silk", "satin": "silk", "chiffon": "silk", "organza": "silk", "velvet": "silk",
    "knit": "knit", "knitted": "knit", "knitwear": "knit", "ribbed": "knit", "crochet": "knit",
    "fleece": "knit", "sweater": "knit", "jumper": "knit", "cable-knit": "knit", "lycra": "knit",
    "spandex": "knit", "leggings": "knit",
    "leather": "leather", "suede": "leather", "faux-leather": "leather", "pleather": "leather",
    "vinyl": "leather", "latex": "leather", "pvc": "leather",
    "wool": "wool", "woolen": "wool", "woollen": "wool", "wool-blend": "wool", "cashmere": "wool",
    "tweed": "wool", "merino": "wool", "felt": "wool", "mohair": "wool",
}
# Material words that only mean the material when the prompt names it outright ("a sweater" is
# knit; "leggings" are knit) rank below explicit fabric words.
IMPLIED_MATERIALS: frozenset[str] = frozenset({"jeans", "sweater", "jumper", "leggings"})

FIT_PHRASES: dict[str, tuple[str, str]] = {
    # length
    "cropped": ("length", "cropped"), "crop": ("length", "cropped"), "crop-top": ("length", "cropped"), "waist-length": ("length", "waist"),
    "hip-length": ("length", "hip"), "longline": ("length", "thigh"), "thigh-length": ("length", "thigh"),
    "mini": ("length", "mini"), "micro": ("length", "mini"), "miniskirt": ("length", "mini"),
    "minidress": ("length", "mini"), "mini-skirt": ("length", "mini"),
    "above-the-knee": ("length", "above-knee"), "above-knee": ("length", "above-knee"),
    "knee-length": ("length", "knee"), "knee-high": ("length", "knee"), "bermudas": ("length", "knee"),
    "below-the-knee": ("length", "below-knee"), "below-knee": ("length", "below-knee"),
    "midi": ("length", "midi"), "mid-calf": ("length", "midi"), "tea-length": ("length", "midi"),
    "calf-length": ("length", "calf"), "capri": ("length", "calf"), "capris": ("length", "calf"),
    "culottes": ("length", "calf"), "seven-eighths": ("length", "calf"),
    "ankle-length": ("length", "ankle"), "maxi": ("length", "ankle"), "maxi-dress": ("length", "ankle"),
    "floor-length": ("length", "floor"), "full-length": ("length", "floor"), "floor-sweeping": ("length", "floor"),
    # sleeves
    "sleeveless": ("sleeve", "sleeveless"), "strapless": ("sleeve", "sleeveless"),
    "spaghetti-strap": ("sleeve", "sleeveless"), "cap-sleeve": ("sleeve", "cap"), "cap-sleeved": ("sleeve", "cap"),
    "short-sleeve": ("sleeve", "short"), "short-sleeved": ("sleeve", "short"),
    "elbow-length": ("sleeve", "elbow"), "three-quarter": ("sleeve", "three-quarter"),
    "3/4": ("sleeve", "three-quarter"), "three-quarter-sleeve": ("sleeve", "three-quarter"),
    "long-sleeve": ("sleeve", "long"), "long-sleeved": ("sleeve", "long"),
    "without-sleeve": ("sleeve", "sleeveless"), "no-sleeve": ("sleeve", "sleeveless"),
    # ease
    "skin-tight": ("ease", "skin-tight"), "skintight": ("ease", "skin-tight"), "bodycon": ("ease", "skin-tight"),
    "skinny": ("ease", "skin-tight"), "tight": ("ease", "fitted"), "fitted": ("ease", "fitted"),
    "slim-fit": ("ease", "fitted"), "slim-fitting": ("ease", "fitted"), "form-fitting": ("ease", "fitted"),
    "snug": ("ease", "fitted"), "tailored": ("ease", "fitted"), "regular-fit": ("ease", "regular"),
    "loose": ("ease", "loose"), "loose-fitting": ("ease", "loose"), "relaxed": ("ease", "loose"),
    "flowy": ("ease", "loose"), "flowing": ("ease", "loose"), "roomy": ("ease", "loose"),
    "oversized": ("ease", "oversized"), "baggy": ("ease", "oversized"), "boxy": ("ease", "oversized"),
    # flare
    "straight-leg": ("flare", "straight"), "pencil": ("flare", "straight"), "a-line": ("flare", "a-line"),
    "flared": ("flare", "flared"), "flare": ("flare", "flared"), "wide-leg": ("flare", "flared"),
    "bootcut": ("flare", "flared"), "bell-bottom": ("flare", "flared"), "circle": ("flare", "full"),
    "twirl": ("flare", "full"), "full": ("flare", "full"), "skater": ("flare", "full"), "puffy": ("flare", "full"),
    # neckline
    "crew-neck": ("neckline", "crew"), "crewneck": ("neckline", "crew"), "v-neck": ("neckline", "v-neck"),
    "v-necked": ("neckline", "v-neck"), "scoop-neck": ("neckline", "scoop"), "scoop": ("neckline", "scoop"),
    "turtleneck": ("neckline", "turtleneck"), "high-neck": ("neckline", "turtleneck"),
    "mock-neck": ("neckline", "turtleneck"), "polo-neck": ("neckline", "turtleneck"),
    "boat-neck": ("neckline", "boat"), "off-the-shoulder": ("neckline", "off-shoulder"),
    "off-shoulder": ("neckline", "off-shoulder"), "halter": ("neckline", "halter"), "halterneck": ("neckline", "halter"),
}
# Length words that only make sense for a garment's hem, by category ("short" skirt vs "short" sleeves).
SHORT_LONG_LENGTH: dict[str, dict[str, str]] = {
    "short": {"upper": "cropped", "lower": "above-knee", "full": "above-knee"},
    "long": {"upper": "thigh", "lower": "ankle", "full": "ankle"},
}

# Words that break a garment's symmetry, for geometry and for texture.
ASYMMETRIC_GEOMETRY: frozenset[str] = frozenset(
    {"asymmetric", "asymmetrical", "one-shoulder", "one-sleeve", "single-sleeve", "side-slit", "wrap", "diagonal-hem",
     "uneven", "one-legged", "off-center", "off-centre"}
)
ASYMMETRIC_TEXTURE: frozenset[str] = frozenset(
    {"asymmetric", "asymmetrical", "logo", "text", "lettering", "letters", "slogan", "initials", "number",
     "numbers", "monogram", "graphic", "badge", "emblem", "patch", "diagonal", "writing", "words", "name", "brand",
     "pocket", "one-shoulder", "off-center", "off-centre"}
)

STOPWORDS: frozenset[str] = frozenset(
    {"a", "an", "the", "of", "with", "and", "in", "on", "to", "for", "is", "are", "her", "his", "their", "its",
     "who", "that", "which", "wearing", "wears", "dressed", "has", "have", "having", "pair", "some", "very",
     "at", "by", "from", "this", "these", "those", "be", "it", "as", "or", "set", "outfit", "clothes", "clothing",
     "she", "he", "they", "them", "style", "look", "over", "under", "plus", "also", "made", "sporting", "wore"}
)
