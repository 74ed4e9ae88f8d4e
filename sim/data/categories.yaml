# SAGE object category table (simulation scenes, queries, CLIP oracle).
#
# Each entry:
#   name      canonical category (CamelCase, unique). Scene objects carry this name.
#   synonyms  lower-case query words/phrases that TARGET this category (singular and plural).
#             The canonical name itself, lower-cased and split at capitals ("DiningTable" ->
#             "dining table"), and a trailing-"s" plural are always added automatically.
#             A synonym may target several categories ("table" -> DiningTable, CoffeeTable,
#             SideTable).
#   procthor  ProcTHOR/AI2-THOR objectTypes that map to this category.
#   size      typical size [width x, depth y, height z] in metres, in the object's own frame
#             (ENU-style: x across the front, y front-to-back, z up). Used when a ProcTHOR
#             house is loaded without an asset database. Values for ProcTHOR types are the
#             medians of the asset database bounding boxes.
#   related   group name; categories in the same group are "related" (the CLIP oracle shares
#             prototypes between them). Related categories are NOT query targets.
#
# The `others` list holds the remaining ProcTHOR object types (small items), each its own
# category with no extra synonyms and no related group.
categories:
  - name: Chair
    synonyms: [chair, chairs, dining chair, dining chairs, office chair, office chairs]
    procthor: [Chair]
    size: [0.48, 0.54, 0.88]
    related: seating
  - name: ArmChair
    synonyms: [armchair, armchairs, arm chair, arm chairs, easy chair, recliner]
    procthor: [ArmChair]
    size: [0.94, 0.89, 0.88]
    related: seating
  - name: Sofa
    synonyms: [sofa, sofas, couch, couches, settee]
    procthor: [Sofa]
    size: [2.40, 0.93, 0.92]
    related: seating
  - name: Stool
    synonyms: [stool, stools, bar stool, bar stools]
    procthor: [Stool]
    size: [0.41, 0.32, 0.67]
    related: seating
  - name: Ottoman
    synonyms: [ottoman, ottomans, footstool, footstools, pouf]
    procthor: [Ottoman, Footstool]
    size: [0.85, 0.52, 0.43]
    related: seating
  - name: DiningTable
    synonyms: [table, tables, dining table, dining tables, kitchen table, meeting table]
    procthor: [DiningTable]
    size: [1.47, 0.96, 0.76]
    related: table
  - name: CoffeeTable
    synonyms: [table, tables, coffee table, coffee tables, low table]
    procthor: [CoffeeTable]
    size: [1.13, 0.66, 0.44]
    related: table
  - name: SideTable
    synonyms: [table, tables, side table, side tables, end table, end tables, nightstand,
               nightstands, night stand, bedside table, bedside tables]
    procthor: [SideTable]
    size: [0.62, 0.39, 0.66]
    related: table
  - name: Desk
    synonyms: [desk, desks, writing desk, office desk, computer desk]
    procthor: [Desk]
    size: [1.39, 0.62, 0.79]
    related: table
  - name: Bed
    synonyms: [bed, beds, double bed, single bed]
    procthor: [Bed]
    size: [1.37, 2.24, 0.91]
    related: bed
  - name: DogBed
    synonyms: [dog bed, dog beds, pet bed]
    procthor: [DogBed]
    size: [0.99, 0.83, 0.18]
    related: bed
  - name: Shelf
    synonyms: [shelf, shelves, shelving unit, shelving units, shelving, rack, shelfs]
    procthor: [ShelvingUnit]
    size: [0.91, 0.34, 1.44]
    related: storage
  - name: Bookcase
    synonyms: [bookcase, bookcases, bookshelf, bookshelves, book shelf, book shelves]
    procthor: []
    size: [0.90, 0.32, 1.90]
    related: storage
  - name: Cabinet
    synonyms: [cabinet, cabinets, cupboard, cupboards, filing cabinet, filing cabinets]
    procthor: []
    size: [0.80, 0.45, 0.90]
    related: storage
  - name: Dresser
    synonyms: [dresser, dressers, chest of drawers, drawers, wardrobe, wardrobes]
    procthor: [Dresser]
    size: [1.20, 0.51, 0.97]
    related: storage
  - name: TVStand
    synonyms: [tv stand, tv stands, tv cabinet, media console, tv unit]
    procthor: [TVStand]
    size: [1.20, 0.60, 0.71]
    related: storage
  - name: Counter
    synonyms: [counter, counters, countertop, countertops, kitchen counter, worktop]
    procthor: [CounterTop]
    size: [2.44, 0.65, 0.94]
    related: storage
  - name: Picture
    synonyms: [picture, pictures, painting, paintings, photo, photos, photograph, poster,
               posters, artwork, frame, wall art]
    procthor: [Painting]
    size: [0.81, 0.03, 0.61]
    related: wall_decor
  - name: Mirror
    synonyms: [mirror, mirrors, wall mirror, wall mirrors]
    procthor: [Mirror]
    size: [0.60, 0.03, 0.90]
    related: wall_decor
  - name: TV
    synonyms: [tv, tvs, television, televisions, tv screen, monitor, monitors, screen, screens]
    procthor: [Television]
    size: [1.14, 0.31, 0.81]
    related: electronics
  - name: Laptop
    synonyms: [laptop, laptops, notebook computer]
    procthor: [Laptop]
    size: [0.40, 0.30, 0.29]
    related: electronics
  - name: Computer
    synonyms: [computer, computers, desktop computer, desktop, pc]
    procthor: [Desktop]
    size: [0.88, 0.25, 0.57]
    related: electronics
  - name: Plant
    synonyms: [plant, plants, house plant, houseplant, houseplants, potted plant,
               potted plants, flower pot]
    procthor: [HousePlant]
    size: [0.36, 0.39, 0.65]
    related: plant
  - name: Lamp
    synonyms: [lamp, lamps, floor lamp, floor lamps, desk lamp, desk lamps, light, reading lamp]
    procthor: [FloorLamp, DeskLamp]
    size: [0.52, 0.51, 1.87]
    related: lighting
  - name: Toilet
    synonyms: [toilet, toilets, wc, lavatory]
    procthor: [Toilet]
    size: [0.53, 0.92, 0.99]
    related: bathroom
  - name: Sink
    synonyms: [sink, sinks, washbasin, basin, wash basin]
    procthor: [Sink]
    size: [0.66, 0.46, 0.15]
    related: bathroom
  - name: Bathtub
    synonyms: [bathtub, bathtubs, bath tub, bath, tub]
    procthor: [Bathtub]
    size: [1.70, 0.75, 0.55]
    related: bathroom
  - name: Fridge
    synonyms: [fridge, fridges, refrigerator, refrigerators, freezer]
    procthor: [Fridge]
    size: [1.00, 0.72, 1.84]
    related: appliance
  - name: Stove
    synonyms: [stove, stoves, oven, ovens, cooker, range]
    procthor: [StoveBurner, Oven]
    size: [0.76, 0.65, 0.92]
    related: appliance
  - name: Microwave
    synonyms: [microwave, microwaves, microwave oven]
    procthor: [Microwave]
    size: [0.61, 0.36, 0.35]
    related: appliance
  - name: WashingMachine
    synonyms: [washing machine, washing machines, washer]
    procthor: [WashingMachine]
    size: [0.68, 0.69, 1.05]
    related: appliance
  - name: ClothesDryer
    synonyms: [clothes dryer, dryer, dryers, tumble dryer]
    procthor: [ClothesDryer]
    size: [0.68, 0.69, 1.05]
    related: appliance
  - name: GarbageCan
    synonyms: [garbage can, trash can, trash cans, bin, bins, waste bin, wastebasket]
    procthor: [GarbageCan]
    size: [0.45, 0.37, 0.56]
    related: container
  - name: Whiteboard
    synonyms: [whiteboard, whiteboards, white board]
    procthor: []
    size: [1.50, 0.03, 1.00]
    related: wall_decor
  - name: Window
    synonyms: [window, windows]
    procthor: [Window]
    size: [1.29, 0.09, 1.22]
  - name: Doorway
    synonyms: [door, doors, doorway, doorways]
    procthor: [Doorway, Doorframe]
    size: [1.50, 0.18, 2.10]

others:
  - {name: AlarmClock, procthor: [AlarmClock], size: [0.19, 0.09, 0.18]}
  - {name: AluminumFoil, procthor: [AluminumFoil], size: [0.24, 0.06, 0.04]}
  - {name: Apple, procthor: [Apple], size: [0.1, 0.1, 0.12]}
  - {name: BaseballBat, procthor: [BaseballBat], size: [0.08, 0.09, 0.96]}
  - {name: BasketBall, procthor: [BasketBall], size: [0.24, 0.24, 0.24]}
  - {name: Blinds, procthor: [Blinds], size: [1.1, 0.03, 0.2]}
  - {name: Book, procthor: [Book], size: [0.22, 0.27, 0.03]}
  - {name: Boots, procthor: [Boots], size: [0.28, 0.22, 0.52]}
  - {name: Bottle, procthor: [Bottle], size: [0.11, 0.11, 0.25]}
  - {name: Bowl, procthor: [Bowl], size: [0.2, 0.2, 0.09]}
  - {name: Box, procthor: [Box], size: [0.4, 0.41, 0.28]}
  - {name: Bread, procthor: [Bread], size: [0.16, 0.29, 0.14]}
  - {name: ButterKnife, procthor: [ButterKnife], size: [0.01, 0.26, 0.03]}
  - {name: CD, procthor: [CD], size: [0.1, 0.1, 0.01]}
  - {name: Candle, procthor: [Candle], size: [0.05, 0.05, 0.17]}
  - {name: Cart, procthor: [Cart], size: [0.71, 0.54, 1.28]}
  - {name: CellPhone, procthor: [CellPhone], size: [0.08, 0.15, 0.01]}
  - {name: Cloth, procthor: [Cloth], size: [0.21, 0.18, 0.02]}
  - {name: CoffeeMachine, procthor: [CoffeeMachine], size: [0.44, 0.44, 0.44]}
  - {name: CreditCard, procthor: [CreditCard], size: [0.09, 0.05, 0.01]}
  - {name: Cup, procthor: [Cup], size: [0.11, 0.11, 0.15]}
  - {name: DishSponge, procthor: [DishSponge], size: [0.07, 0.14, 0.03]}
  - {name: Dumbbell, procthor: [Dumbbell], size: [0.13, 0.33, 0.13]}
  - {name: Egg, procthor: [Egg], size: [0.05, 0.05, 0.08]}
  - {name: Faucet, procthor: [Faucet], size: [0.27, 0.25, 0.22]}
  - {name: Fork, procthor: [Fork], size: [0.03, 0.23, 0.03]}
  - {name: GarbageBag, procthor: [GarbageBag], size: [0.51, 0.52, 0.56]}
  - {name: HandTowel, procthor: [HandTowel], size: [0.13, 0.04, 0.4]}
  - {name: HandTowelHolder, procthor: [HandTowelHolder], size: [0.17, 0.05, 0.21]}
  - {name: Kettle, procthor: [Kettle], size: [0.2, 0.21, 0.19]}
  - {name: KeyChain, procthor: [KeyChain], size: [0.13, 0.07, 0.01]}
  - {name: Knife, procthor: [Knife], size: [0.01, 0.33, 0.05]}
  - {name: Ladle, procthor: [Ladle], size: [0.08, 0.29, 0.05]}
  - {name: LaundryHamper, procthor: [LaundryHamper], size: [0.55, 0.43, 0.74]}
  - {name: Lettuce, procthor: [Lettuce], size: [0.15, 0.24, 0.15]}
  - {name: LightSwitch, procthor: [LightSwitch], size: [0.13, 0.03, 0.15]}
  - {name: Mug, procthor: [Mug], size: [0.13, 0.09, 0.1]}
  - {name: Newspaper, procthor: [Newspaper], size: [0.33, 0.13, 0.03]}
  - {name: Pan, procthor: [Pan], size: [0.28, 0.43, 0.05]}
  - {name: PaperTowelRoll, procthor: [PaperTowelRoll], size: [0.08, 0.06, 0.21]}
  - {name: Pen, procthor: [Pen], size: [0.01, 0.2, 0.01]}
  - {name: Pencil, procthor: [Pencil], size: [0.01, 0.18, 0.01]}
  - {name: PepperShaker, procthor: [PepperShaker], size: [0.07, 0.07, 0.11]}
  - {name: Pillow, procthor: [Pillow], size: [0.43, 0.35, 0.14]}
  - {name: Plate, procthor: [Plate], size: [0.24, 0.24, 0.02]}
  - {name: Plunger, procthor: [Plunger], size: [0.15, 0.15, 0.54]}
  - {name: Pot, procthor: [Pot], size: [0.29, 0.31, 0.16]}
  - {name: Potato, procthor: [Potato], size: [0.08, 0.12, 0.08]}
  - {name: RemoteControl, procthor: [RemoteControl], size: [0.06, 0.21, 0.02]}
  - {name: RoomDecor, procthor: [RoomDecor], size: [0.3, 0.37, 1.34]}
  - {name: Safe, procthor: [Safe], size: [0.4, 0.45, 0.4]}
  - {name: SaltShaker, procthor: [SaltShaker], size: [0.07, 0.07, 0.11]}
  - {name: ScrubBrush, procthor: [ScrubBrush], size: [0.13, 0.13, 0.48]}
  - {name: ShowerCurtain, procthor: [ShowerCurtain], size: [0.34, 0.33, 1.66]}
  - {name: ShowerHead, procthor: [ShowerHead], size: [0.23, 0.25, 1.41]}
  - {name: SoapBar, procthor: [SoapBar], size: [0.05, 0.09, 0.02]}
  - {name: SoapBottle, procthor: [SoapBottle], size: [0.12, 0.1, 0.24]}
  - {name: Spatula, procthor: [Spatula], size: [0.06, 0.3, 0.02]}
  - {name: Spoon, procthor: [Spoon], size: [0.04, 0.21, 0.02]}
  - {name: SprayBottle, procthor: [SprayBottle], size: [0.03, 0.11, 0.25]}
  - {name: Statue, procthor: [Statue], size: [0.19, 0.15, 0.35]}
  - {name: TableTopDecor, procthor: [TableTopDecor], size: [0.4, 0.31, 0.14]}
  - {name: TeddyBear, procthor: [TeddyBear], size: [0.47, 0.33, 0.47]}
  - {name: TennisRacket, procthor: [TennisRacket], size: [0.26, 0.65, 0.04]}
  - {name: TissueBox, procthor: [TissueBox], size: [0.2, 0.1, 0.15]}
  - {name: Toaster, procthor: [Toaster], size: [0.22, 0.36, 0.21]}
  - {name: ToiletPaper, procthor: [ToiletPaper], size: [0.07, 0.07, 0.12]}
  - {name: ToiletPaperHanger, procthor: [ToiletPaperHanger], size: [0.23, 0.1, 0.08]}
  - {name: Tomato, procthor: [Tomato], size: [0.12, 0.13, 0.1]}
  - {name: Towel, procthor: [Towel], size: [0.41, 0.04, 0.59]}
  - {name: TowelHolder, procthor: [TowelHolder], size: [0.66, 0.11, 0.04]}
  - {name: VacuumCleaner, procthor: [VacuumCleaner], size: [0.36, 0.31, 1.01]}
  - {name: Vase, procthor: [Vase], size: [0.18, 0.17, 0.21]}
  - {name: Watch, procthor: [Watch], size: [0.08, 0.05, 0.04]}
  - {name: WateringCan, procthor: [WateringCan], size: [0.15, 0.27, 0.19]}
  - {name: WineBottle, procthor: [WineBottle], size: [0.09, 0.09, 0.33]}
