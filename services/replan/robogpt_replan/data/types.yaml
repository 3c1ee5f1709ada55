# Lexicon of the ALFRED / AI2-THOR object types that Re-Plan embeds.
#
# One entry per type in robogpt_shared.ontology (118). Written from general English usage and the
# AI2-THOR object descriptions, for every type, not tuned case by case on the dev set.
#   aliases: other names for the same thing ("couch" for Sofa); the split type name is added by code.
#   kind:    the class within which things stand in for each other in a household task, as people
#            substitute when the named thing is absent: a utensil for a utensil of the same use (a
#            ladle for a spoon: both scoop; a fork spears and a spatula flips, so each is its own
#            kind, as replan_dev's Fork case says), cookware for cookware, a dish for a dish, a seat
#            for a seat, a writing tool for a writing tool, a flat surface for a flat surface.
#            Knives are their own kind (they cut). For a type target, another kind is refused by the
#            role check (robogpt_replan.roles.kindred), which also guards what a kind alone would
#            allow: a pot is no fridge, a spoon does not cut.
#   is_a:    broader categories a person may name instead ("fruit", "seat"). Matched only when the
#            target is free text: asking for "cutlery" may be answered by a Spoon, but asking for the
#            type Fork is not asking for any cutlery, and the type Curtains is not any curtain.
#   gloss:   a short generic description (documentation, and the "gloss" representation in the sweep).
AlarmClock: {aliases: [alarm clock, clock], kind: clock, is_a: [timepiece], gloss: a small bedside clock that rings an alarm}
Apple: {aliases: [apple], kind: apple, is_a: [fruit, food, produce], gloss: a round red or green fruit}
ArmChair: {aliases: [armchair, easy chair], kind: seat, is_a: [chair, seat, furniture], gloss: a padded chair with arm rests for one person}
BaseballBat: {aliases: [baseball bat, bat], kind: bat, is_a: [sports equipment], gloss: a wooden club for hitting a ball}
BasketBall: {aliases: [basketball], kind: basketball, is_a: [ball, sports equipment, toy], gloss: a large orange rubber ball}
Bathtub: {aliases: [bathtub, bath, tub], kind: bathtub, is_a: [bathroom fixture], gloss: a large tub to bathe in}
BathtubBasin: {aliases: [bathtub basin, tub basin, inside of the bathtub], kind: basin, is_a: [basin, bathtub], gloss: the hollow of a bathtub that holds water}
Bed: {aliases: [bed], kind: bed, is_a: [furniture], gloss: a piece of furniture to sleep on}
Blinds: {aliases: [blinds, window blinds, shades], kind: window covering, is_a: [window covering], gloss: slats that cover a window}
Book: {aliases: [book], kind: book, is_a: [reading material], gloss: bound printed pages to read}
Boots: {aliases: [boots, boot], kind: footwear, is_a: [footwear, shoes], gloss: a pair of tall shoes}
Bowl: {aliases: [bowl], kind: dish, is_a: [dish, tableware, container], gloss: a deep round dish for soup or cereal}
Box: {aliases: [box, cardboard box], kind: box, is_a: [container], gloss: a cardboard container with flaps}
Bread: {aliases: [bread, loaf of bread], kind: bread, is_a: [food, baked goods], gloss: a loaf of baked dough}
ButterKnife: {aliases: [butter knife, table knife], kind: knife, is_a: [knife, cutlery, utensil], gloss: a blunt knife for spreading butter}
Cabinet: {aliases: [cabinet, cupboard], kind: cabinet, is_a: [storage, furniture], gloss: a cupboard with a door for storing things}
Candle: {aliases: [candle], kind: candle, is_a: [decoration], gloss: a stick of wax with a wick}
Cart: {aliases: [cart, trolley], kind: cart, is_a: [furniture], gloss: a small wheeled trolley with shelves}
CD: {aliases: [cd, compact disc, disc], kind: disc, is_a: [media], gloss: a compact disc}
CellPhone: {aliases: [cell phone, phone, mobile phone, smartphone], kind: phone, is_a: [electronic device], gloss: a mobile telephone}
Chair: {aliases: [chair], kind: seat, is_a: [seat, furniture], gloss: a seat with a back for one person}
Cloth: {aliases: [cloth, rag, washcloth], kind: cleaning cloth, is_a: [cleaning tool, textile], gloss: a piece of fabric for wiping}
CoffeeMachine: {aliases: [coffee machine, coffee maker], kind: coffee maker, is_a: [kitchen appliance, appliance], gloss: an appliance that brews coffee}
CounterTop: {aliases: [countertop, counter, kitchen counter], kind: flat surface, is_a: [work surface], gloss: the flat work surface on top of kitchen or bathroom cabinets}
CreditCard: {aliases: [credit card, card, bank card], kind: card, is_a: [personal item], gloss: a plastic payment card}
Cup: {aliases: [cup, drinking cup], kind: drinking cup, is_a: [drinking vessel, tableware], gloss: a small open vessel to drink from}
Curtains: {aliases: [curtains, window curtains, drapes], kind: window covering, is_a: [window covering], gloss: fabric hung to cover a window}
Desk: {aliases: [desk, writing desk], kind: flat surface, is_a: [table, work surface, furniture], gloss: a table for writing or working at}
DeskLamp: {aliases: [desk lamp, table lamp], kind: lamp, is_a: [lamp, light], gloss: a small electric lamp for a desk or table}
DishSponge: {aliases: [dish sponge, sponge, scrubber], kind: cleaning cloth, is_a: [cleaning tool], gloss: a sponge for washing dishes}
Drawer: {aliases: [drawer], kind: drawer, is_a: [storage], gloss: a sliding box in a piece of furniture}
Dresser: {aliases: [dresser, chest of drawers, bureau], kind: flat surface, is_a: [storage furniture, furniture], gloss: a low chest of drawers with a flat top}
Egg: {aliases: [egg, chicken egg], kind: egg, is_a: [food], gloss: a hen's egg}
FloorLamp: {aliases: [floor lamp, standing lamp], kind: lamp, is_a: [lamp, light], gloss: a tall lamp that stands on the floor}
Footstool: {aliases: [footstool, foot stool, footrest], kind: seat, is_a: [stool, seat, furniture], gloss: a low stool to rest the feet on}
Fork: {aliases: [fork], kind: fork, is_a: [cutlery, utensil], gloss: a pronged utensil for eating}
Fridge: {aliases: [fridge, refrigerator], kind: fridge, is_a: [kitchen appliance, appliance], gloss: a cold cabinet that keeps food cool}
GarbageCan: {aliases: [garbage can, trash can, trash bin, wastebasket, bin], kind: garbage can, is_a: [container], gloss: a bin for rubbish}
Glassbottle: {aliases: [glass bottle, bottle], kind: bottle, is_a: [container], gloss: an empty glass bottle}
HandTowel: {aliases: [hand towel], kind: towel, is_a: [towel, textile], gloss: a small towel for drying hands}
HandTowelHolder: {aliases: [hand towel holder, towel ring], kind: towel holder, is_a: [holder], gloss: a ring or bar that holds a hand towel}
HousePlant: {aliases: [house plant, potted plant, plant], kind: plant, is_a: [decoration], gloss: a plant growing in a pot indoors}
Kettle: {aliases: [kettle, tea kettle, teapot], kind: cookware, is_a: [cookware], gloss: a pot with a spout for boiling water}
KeyChain: {aliases: [key chain, keys, key ring], kind: keys, is_a: [personal item], gloss: a ring holding a set of keys}
Knife: {aliases: [knife, kitchen knife], kind: knife, is_a: [cutlery, utensil], gloss: a sharp blade for cutting food}
Ladle: {aliases: [ladle], kind: spoon, is_a: [utensil], gloss: a deep long-handled spoon for serving soup}
Laptop: {aliases: [laptop, laptop computer, computer], kind: computer, is_a: [electronic device], gloss: a portable computer}
LaundryHamper: {aliases: [laundry hamper, hamper, laundry basket], kind: hamper, is_a: [container], gloss: a basket for dirty clothes}
LaundryHamperLid: {aliases: [laundry hamper lid, hamper lid], kind: lid, is_a: [lid], gloss: the lid of a laundry hamper}
Lettuce: {aliases: [lettuce, head of lettuce], kind: lettuce, is_a: [vegetable, food, produce], gloss: a leafy green salad vegetable}
LightSwitch: {aliases: [light switch, switch], kind: switch, is_a: [wall fixture], gloss: a wall switch that turns the lights on and off}
Microwave: {aliases: [microwave, microwave oven], kind: microwave, is_a: [kitchen appliance, appliance, oven], gloss: an oven that heats food with microwaves}
Mirror: {aliases: [mirror], kind: mirror, is_a: [wall fixture], gloss: a reflecting glass on a wall}
Mug: {aliases: [mug, coffee mug], kind: drinking cup, is_a: [cup, drinking vessel, tableware], gloss: a large cup with a handle for hot drinks}
Newspaper: {aliases: [newspaper], kind: newspaper, is_a: [reading material], gloss: folded printed sheets of news}
Ottoman: {aliases: [ottoman, pouf, footstool], kind: seat, is_a: [seat, furniture], gloss: a low padded seat or footrest without a back}
Painting: {aliases: [painting, picture], kind: picture, is_a: [wall art, decoration], gloss: a framed picture on a wall}
Pan: {aliases: [pan, frying pan, skillet], kind: cookware, is_a: [cookware], gloss: a shallow pan for frying}
PaperTowel: {aliases: [paper towel, paper towels], kind: paper tissue, is_a: [paper product], gloss: a sheet of absorbent paper}
PaperTowelRoll: {aliases: [paper towel roll, roll of paper towels, paper towels, kitchen roll], kind: paper tissue, is_a: [paper product], gloss: a roll of absorbent paper sheets}
Pen: {aliases: [pen, ballpoint pen], kind: writing tool, is_a: [writing tool], gloss: an ink pen for writing}
Pencil: {aliases: [pencil], kind: writing tool, is_a: [writing tool], gloss: a wooden pencil for writing}
PepperShaker: {aliases: [pepper shaker, pepper mill, pepper], kind: pepper shaker, is_a: [condiment, shaker], gloss: a small container that shakes out pepper}
Pillow: {aliases: [pillow, cushion], kind: pillow, is_a: [bedding, textile], gloss: a soft cushion for the head or a sofa}
Plate: {aliases: [plate, dinner plate], kind: dish, is_a: [dish, tableware], gloss: a flat dish to eat from}
Plunger: {aliases: [plunger, toilet plunger], kind: plunger, is_a: [cleaning tool], gloss: a rubber cup on a stick for clearing drains}
Poster: {aliases: [poster], kind: poster, is_a: [wall art, decoration], gloss: a large printed sheet hung on a wall}
Pot: {aliases: [pot, cooking pot, saucepan], kind: cookware, is_a: [cookware], gloss: a deep round pan for cooking}
Potato: {aliases: [potato], kind: potato, is_a: [vegetable, food, produce], gloss: a starchy root vegetable}
RemoteControl: {aliases: [remote control, remote, tv remote, clicker], kind: remote control, is_a: [electronic device], gloss: a handheld device that controls a television}
Safe: {aliases: [safe, strongbox], kind: safe, is_a: [storage], gloss: a locked metal box for valuables}
SaltShaker: {aliases: [salt shaker, salt], kind: salt shaker, is_a: [condiment, shaker], gloss: a small container that shakes out salt}
ScrubBrush: {aliases: [scrub brush, scrubbing brush, toilet brush], kind: brush, is_a: [cleaning tool], gloss: a stiff brush for scrubbing}
Shelf: {aliases: [shelf, shelves, bookshelf], kind: flat surface, is_a: [storage, furniture], gloss: a flat board fixed to a wall or in a bookcase}
ShowerDoor: {aliases: [shower door], kind: shower screen, is_a: [door], gloss: a glass door that closes off a shower}
ShowerGlass: {aliases: [shower glass, glass shower panel], kind: shower screen, is_a: [glass panel], gloss: a fixed glass panel beside a shower}
Sink: {aliases: [sink], kind: sink, is_a: [basin, fixture], gloss: a basin with a tap for washing}
SinkBasin: {aliases: [sink basin, sink, washbasin, wash basin], kind: basin, is_a: [basin, fixture], gloss: the bowl of a sink that holds water}
SoapBar: {aliases: [soap bar, bar of soap, soap], kind: soap, is_a: [toiletries], gloss: a solid bar of soap}
SoapBottle: {aliases: [soap bottle, soap dispenser, liquid soap], kind: soap, is_a: [bottle, toiletries], gloss: a pump bottle of liquid soap}
Sofa: {aliases: [sofa, couch, settee], kind: seat, is_a: [seat, furniture], gloss: a long upholstered seat for several people}
Spatula: {aliases: [spatula, turner], kind: turner, is_a: [utensil], gloss: a flat utensil for flipping food}
Spoon: {aliases: [spoon], kind: spoon, is_a: [cutlery, utensil], gloss: a utensil with a small shallow bowl for eating}
SprayBottle: {aliases: [spray bottle, spray], kind: spray bottle, is_a: [bottle, cleaning tool], gloss: a bottle with a trigger that sprays liquid}
Statue: {aliases: [statue, figurine, sculpture], kind: statue, is_a: [decoration], gloss: a small carved figure}
StoveBurner: {aliases: [stove burner, burner, stove, hob], kind: stove, is_a: [kitchen appliance], gloss: a ring on a stove that heats a pan}
StoveKnob: {aliases: [stove knob, burner knob], kind: knob, is_a: [control], gloss: a dial that turns a stove burner on and off}
DiningTable: {aliases: [dining table, kitchen table], kind: flat surface, is_a: [table, furniture], gloss: a table to eat meals at}
CoffeeTable: {aliases: [coffee table], kind: flat surface, is_a: [table, furniture], gloss: a low table in front of a sofa}
SideTable: {aliases: [side table, end table, nightstand, bedside table], kind: flat surface, is_a: [table, furniture], gloss: a small table beside a sofa or bed}
TeddyBear: {aliases: [teddy bear, stuffed animal, teddy], kind: stuffed toy, is_a: [toy], gloss: a soft stuffed toy bear}
Television: {aliases: [television, tv, tv set], kind: television, is_a: [electronic device], gloss: a screen for watching programmes}
TennisRacket: {aliases: [tennis racket, racket], kind: racket, is_a: [sports equipment], gloss: a strung racket for hitting a tennis ball}
TissueBox: {aliases: [tissue box, tissues, box of tissues], kind: paper tissue, is_a: [paper product], gloss: a box of paper tissues}
Toaster: {aliases: [toaster], kind: toaster, is_a: [kitchen appliance, appliance], gloss: an appliance that toasts slices of bread}
Toilet: {aliases: [toilet, lavatory], kind: toilet, is_a: [bathroom fixture, fixture], gloss: a bowl with a seat for using the bathroom}
ToiletPaper: {aliases: [toilet paper, toilet roll], kind: paper tissue, is_a: [paper product], gloss: a roll of soft paper for the toilet}
ToiletPaperHanger: {aliases: [toilet paper hanger, toilet paper holder, toilet roll holder], kind: toilet paper holder, is_a: [holder], gloss: a bar on the wall that holds a toilet roll}
ToiletPaperRoll: {aliases: [toilet paper roll, toilet roll], kind: paper tissue, is_a: [paper product], gloss: a roll of toilet paper}
Tomato: {aliases: [tomato], kind: tomato, is_a: [vegetable, fruit, food, produce], gloss: a red juicy fruit used as a vegetable}
Towel: {aliases: [towel, bath towel], kind: towel, is_a: [textile], gloss: a large cloth for drying the body}
TowelHolder: {aliases: [towel holder, towel rack, towel bar], kind: towel holder, is_a: [holder], gloss: a bar on the wall that holds towels}
TVStand: {aliases: [tv stand, tv cabinet, media console], kind: flat surface, is_a: [stand, furniture], gloss: a low cabinet that a television stands on}
Vase: {aliases: [vase, flower vase], kind: vase, is_a: [container, decoration], gloss: an open container for flowers}
Watch: {aliases: [watch, wristwatch], kind: watch, is_a: [timepiece, personal item], gloss: a small clock worn on the wrist}
WateringCan: {aliases: [watering can], kind: watering can, is_a: [gardening tool], gloss: a can with a spout for watering plants}
Window: {aliases: [window], kind: window, is_a: [wall fixture], gloss: a glass opening in a wall}
WineBottle: {aliases: [wine bottle], kind: bottle, is_a: [bottle, container], gloss: a glass bottle for wine}
AppleSliced: {aliases: [apple slice, sliced apple, slice of apple], kind: apple slice, is_a: [fruit, food], gloss: a slice cut from an apple}
BreadSliced: {aliases: [bread slice, slice of bread, sliced bread], kind: bread slice, is_a: [food], gloss: a slice cut from a loaf of bread}
LettuceSliced: {aliases: [lettuce slice, sliced lettuce, shredded lettuce], kind: lettuce slice, is_a: [vegetable, food], gloss: a slice cut from a lettuce}
PotatoSliced: {aliases: [potato slice, sliced potato, slice of potato], kind: potato slice, is_a: [vegetable, food], gloss: a slice cut from a potato}
TomatoSliced: {aliases: [tomato slice, sliced tomato, slice of tomato], kind: tomato slice, is_a: [vegetable, food], gloss: a slice cut from a tomato}
Faucet: {aliases: [faucet, tap], kind: faucet, is_a: [fixture], gloss: a tap that lets water into a sink}
Lamp: {aliases: [lamp], kind: lamp, is_a: [light], gloss: an electric light on a stand}
ShowerCurtain: {aliases: [shower curtain], kind: shower screen, is_a: [curtain], gloss: a waterproof curtain that closes off a shower}
ShowerHead: {aliases: [shower head, shower], kind: shower head, is_a: [fixture], gloss: the nozzle that sprays water in a shower}
PaintingHanger: {aliases: [painting hanger, picture hook], kind: hook, is_a: [wall fixture], gloss: a hook on a wall for hanging a picture}
