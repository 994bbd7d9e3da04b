; envlex household domain: the 15 primitive actions of VEIL-500 as typed, lifted schemas.
;
; The domain is the same for every environment. Everything object-specific (which knob
; lights which stove fire, which button switches which device, what a tap fills, what each
; receptacle can hold, ...) is stated in the problem as static facts about the objects
; present (see envlex.planning.pddl.static_facts).
;
; VEIL action -> PDDL action (hidden arguments are fixed by the static wiring facts):
;   moveto O            (moveto O)
;   grasp O / release O (grasp O) / (release O)
;   keep O R O2         (keep O R' O2), R' = onto | into | inside for On | In | Inside
;   place O O2          (place O O2)
;   turn O              (turn O HOST DEVICE STATE)      from (host O HOST) (switches O DEVICE)
;   press O             (press O HOST DEVICE POWER)          (switch-state O STATE|POWER)
;   open O / close O    (open O HOST DEVICE STATE)           and (is-knob|is-button|is-door O)
;   wait                (wait)
;   pour O              (pour O O)                      pouring out: source = target
;   pour O O2           (pour O O2)
;   add/scoop/squeeze/insert O O2   same two arguments
;
; A control is operated from its HOST: the robot must be near the host (knobs, always),
; or near or holding it (doors, buttons: a remote, a bag; tested in the effect conditions). Two-object actions (pour, add, scoop, squeeze, insert, place) need the
; second object held, as every recorded one had it. Conditions are checked in the state
; before the action; deletes are applied before adds.

(define (domain household)
  (:requirements :typing :negative-preconditions :equality
                 :conditional-effects :universal-preconditions)
  (:types
    thing statename relword - object
    device tool - thing
    tap - device
    content channel stock switchstate - statename)
  (:constants
    robot - thing
    onto into inside - relword)
  (:predicates
    ; fluents (compared with the recorded environments)
    (state ?o - thing ?s - statename)
    (near ?a - thing ?b - thing)
    (grasping ?a - thing ?b - thing)
    (on ?a - thing ?b - thing)
    (in ?a - thing ?b - thing)
    ; static affordances (VEIL spelling, lower case)
    (isgraspable ?o - thing) (ispourable ?o - thing) (isplaceableon ?o - thing)
    (isplaceablein ?o - thing) (isplacable ?o - thing) (isscoopable ?o - thing)
    (issqueezeable ?o - thing) (isaddable ?o - thing) (isturnable ?o - thing)
    (turnable ?o - thing) (openable ?o - thing) (pressable ?o - thing)
    ; static wiring
    (keepable ?r - relword ?y - thing)
    ; a knob, button or door X is operated from (host X H) and sets (state D S) for
    ; (switches X D) and (switch-state X S); the wiring is split into binary facts
    (is-knob ?x - thing) (is-button ?x - thing) (is-door ?x - thing)
    (host ?x - thing ?h - thing)
    (switches ?x - thing ?d - device)
    (switch-state ?x - thing ?s - switchstate)
    (opening-stops ?x - thing ?s - switchstate)
    (power-button ?b - thing)
    (raises ?b - thing ?s - statename)
    (lowers ?b - thing ?s - statename)
    (channel-up ?b - thing)
    (channel-down ?b - thing)
    (next-channel ?c1 - channel ?c2 - channel)
    ; a tap device D runs content C onto basin P while (state D S)
    (tap-of ?p - thing ?d - device) (tap-state ?d - device ?s - switchstate)
    (tap-content ?d - device ?c - content)
    ; a device that fills the held vessels with C when switched on (a water dispenser)
    (dispenses ?d - device ?c - content)
    (can-hold ?o - thing ?c - content)
    (confers ?x - thing ?c - content)
    (ingredient ?x - thing)
    (isportion ?x - thing)
    (portion-stock ?x - thing ?s - stock) (portion-content ?x - thing ?c - content))

  (:action moveto
    :parameters (?x - thing)
    :precondition (not (= ?x robot))
    :effect (near robot ?x))

  ; Grasping lifts the object out of every spatial relation (what lay in it falls out too).
  (:action grasp
    :parameters (?x - thing)
    :precondition (and (near robot ?x) (isgraspable ?x))
    :effect (and (grasping robot ?x) (not (near robot ?x))
                 (forall (?o - thing)
                   (when (not (= ?o ?x))
                     (and (not (on ?x ?o)) (not (in ?x ?o))
                          (not (on ?o ?x)) (not (in ?o ?x)))))))

  (:action release
    :parameters (?x - thing)
    :precondition (grasping robot ?x)
    :effect (not (grasping robot ?x)))

  ; keep X inside Y only lets go of X (the recorded simulator adds no relation for it).
  (:action keep
    :parameters (?x - thing ?r - relword ?y - thing)
    :precondition (and (grasping robot ?x) (near robot ?y) (keepable ?r ?y) (not (= ?x ?y)))
    :effect (and (not (grasping robot ?x))
                 (when (= ?r onto) (on ?x ?y))
                 (when (= ?r into) (in ?x ?y))
                 (forall (?d - tap ?s - switchstate ?c - content)
                   (when (and (= ?r onto) (tap-of ?y ?d) (tap-state ?d ?s) (tap-content ?d ?c)
                              (state ?d ?s) (can-hold ?x ?c))
                     (state ?x ?c)))))

  ; place a utensil (fork, spoon) into something held.
  (:action place
    :parameters (?x - thing ?y - thing)
    :precondition (and (grasping robot ?x) (isplacable ?x) (grasping robot ?y) (not (= ?x ?y)))
    :effect (and (not (grasping robot ?x)) (in ?x ?y)))

  ; Turning a knob toggles its switch; switching on fills what stands on the host.
  (:action turn
    :parameters (?k - thing ?h - thing ?d - device ?s - switchstate)
    :precondition (and (is-knob ?k) (host ?k ?h) (switches ?k ?d) (switch-state ?k ?s)
                       (near robot ?h))
    :effect (and (when (not (state ?d ?s)) (state ?d ?s))
                 (when (state ?d ?s) (not (state ?d ?s)))
                 (forall (?o - thing ?c - content)
                   (when (and (not (state ?d ?s)) (tap-of ?h ?d) (tap-content ?d ?c) (on ?o ?h)
                              (can-hold ?o ?c))
                     (state ?o ?c)))))

  ; Doors, lids and buttons are operated from their HOST, which the robot must be near or
  ; hold (a remote, a bag). Without disjunctive preconditions this reach test sits in the
  ; effect conditions, once for each way of reaching: out of reach, nothing happens.
  (:action open
    :parameters (?x - thing ?h - thing ?d - device ?s - switchstate)
    :precondition (and (is-door ?x) (host ?x ?h) (switches ?x ?d) (switch-state ?x ?s)
                       (not (state ?d ?s)))
    :effect (and (when (near robot ?h) (state ?d ?s))
                 (when (grasping robot ?h) (state ?d ?s))
                 (forall (?s2 - switchstate)
                   (when (and (near robot ?h) (opening-stops ?x ?s2)) (not (state ?d ?s2))))
                 (forall (?s2 - switchstate)
                   (when (and (grasping robot ?h) (opening-stops ?x ?s2)) (not (state ?d ?s2))))))

  (:action close
    :parameters (?x - thing ?h - thing ?d - device ?s - switchstate)
    :precondition (and (is-door ?x) (host ?x ?h) (switches ?x ?d) (switch-state ?x ?s)
                       (state ?d ?s))
    :effect (and (when (near robot ?h) (not (state ?d ?s)))
                 (when (grasping robot ?h) (not (state ?d ?s)))))

  ; A button acts on its device: power buttons toggle the power state (and a dispenser
  ; fills what the robot holds); volume and channel buttons work while the power is on.
  (:action press
    :parameters (?b - thing ?h - thing ?d - device ?g - switchstate)
    :precondition (and (is-button ?b) (host ?b ?h) (switches ?b ?d) (switch-state ?b ?g))
    :effect (and
                 (when (and (near robot ?h) (power-button ?b) (not (state ?d ?g))) (state ?d ?g))
                 (when (and (near robot ?h) (power-button ?b) (state ?d ?g)) (not (state ?d ?g)))
                 (forall (?o - thing ?c - content)
                   (when (and (near robot ?h) (power-button ?b) (not (state ?d ?g))
                              (dispenses ?d ?c) (grasping robot ?o) (can-hold ?o ?c))
                     (state ?o ?c)))
                 (forall (?s - statename)
                   (when (and (near robot ?h) (raises ?b ?s) (state ?d ?g)) (state ?d ?s)))
                 (forall (?s - statename)
                   (when (and (near robot ?h) (lowers ?b ?s) (state ?d ?g)) (not (state ?d ?s))))
                 (forall (?c1 - channel ?c2 - channel)
                   (when (and (near robot ?h) (channel-up ?b) (state ?d ?g) (state ?d ?c1)
                              (next-channel ?c1 ?c2))
                     (and (not (state ?d ?c1)) (state ?d ?c2))))
                 (forall (?c1 - channel ?c2 - channel)
                   (when (and (near robot ?h) (channel-down ?b) (state ?d ?g) (state ?d ?c1)
                              (next-channel ?c2 ?c1))
                     (and (not (state ?d ?c1)) (state ?d ?c2))))
                 (when (and (grasping robot ?h) (power-button ?b) (not (state ?d ?g))) (state ?d ?g))
                 (when (and (grasping robot ?h) (power-button ?b) (state ?d ?g)) (not (state ?d ?g)))
                 (forall (?o - thing ?c - content)
                   (when (and (grasping robot ?h) (power-button ?b) (not (state ?d ?g))
                              (dispenses ?d ?c) (grasping robot ?o) (can-hold ?o ?c))
                     (state ?o ?c)))
                 (forall (?s - statename)
                   (when (and (grasping robot ?h) (raises ?b ?s) (state ?d ?g)) (state ?d ?s)))
                 (forall (?s - statename)
                   (when (and (grasping robot ?h) (lowers ?b ?s) (state ?d ?g)) (not (state ?d ?s))))
                 (forall (?c1 - channel ?c2 - channel)
                   (when (and (grasping robot ?h) (channel-up ?b) (state ?d ?g) (state ?d ?c1)
                              (next-channel ?c1 ?c2))
                     (and (not (state ?d ?c1)) (state ?d ?c2))))
                 (forall (?c1 - channel ?c2 - channel)
                   (when (and (grasping robot ?h) (channel-down ?b) (state ?d ?g) (state ?d ?c1)
                              (next-channel ?c2 ?c1))
                     (and (not (state ?d ?c1)) (state ?d ?c2))))))

  ; wait changes nothing. Its one effect never changes a state (it re-adds an atom only
  ; when the atom already holds); it is there because writers drop an empty :effect and
  ; Fast Downward then rejects the action.
  (:action wait
    :parameters ()
    :precondition (and)
    :effect (when (near robot robot) (near robot robot)))

  ; pour X X empties X; pour X Y copies X's contents into Y (X keeps them).
  (:action pour
    :parameters (?x - thing ?y - thing)
    :precondition (and (grasping robot ?x) (ispourable ?x) (grasping robot ?y))
    :effect (and (forall (?c - content)
                   (when (and (= ?x ?y) (state ?x ?c)) (not (state ?x ?c))))
                 (forall (?c - content)
                   (when (and (not (= ?x ?y)) (state ?x ?c) (can-hold ?y ?c)) (state ?y ?c)))))

  ; add an ingredient (it goes into Y) or a portion (taken from a held scooping tool's stock).
  (:action add
    :parameters (?x - thing ?y - thing)
    :precondition (and (ingredient ?x) (grasping robot ?y) (not (= ?x ?y)))
    :effect (and (when (and (isaddable ?x) (grasping robot ?x))
                   (and (not (grasping robot ?x)) (in ?x ?y)))
                 (forall (?c - content)
                   (when (and (confers ?x ?c) (grasping robot ?x) (can-hold ?y ?c))
                     (state ?y ?c)))
                 (forall (?t - tool ?s - stock ?c - content)
                   (when (and (portion-stock ?x ?s) (portion-content ?x ?c) (grasping robot ?t) (isscoopable ?t)
                              (state ?t ?s) (can-hold ?y ?c))
                     (state ?y ?c)))
                 (forall (?t - tool ?s - stock ?c - content)
                   (when (and (portion-stock ?x ?s) (portion-content ?x ?c) (grasping robot ?t) (isscoopable ?t) (state ?t ?s))
                     (not (state ?t ?s))))))

  ; scoop with a held tool X from Y: the tool takes Y's stock.
  (:action scoop
    :parameters (?x - thing ?y - thing)
    :precondition (and (grasping robot ?x) (isscoopable ?x) (not (= ?x ?y))
                       (grasping robot ?y))
    :effect (forall (?s - stock) (when (state ?y ?s) (state ?x ?s))))

  (:action squeeze
    :parameters (?x - thing ?y - thing)
    :precondition (and (grasping robot ?x) (issqueezeable ?x) (not (= ?x ?y))
                       (grasping robot ?y))
    :effect (forall (?c - content)
              (when (and (state ?x ?c) (can-hold ?y ?c)) (state ?y ?c))))

  ; insert X into Y: X goes in and passes on its contents (a CD into a console).
  (:action insert
    :parameters (?x - thing ?y - thing)
    :precondition (and (grasping robot ?x) (grasping robot ?y) (not (= ?x ?y)))
    :effect (and (not (grasping robot ?x)) (in ?x ?y)
                 (forall (?c - content)
                   (when (and (state ?x ?c) (can-hold ?y ?c)) (state ?y ?c))))))
