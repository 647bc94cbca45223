<?xml version="1.0" encoding="UTF-8"?>
<!--
  The FMI interface of CodEnd.fmu: the one source of truth. build.rs reads this file, checks it
  (unique names and value references, units, ModelStructure) and generates the Rust variable
  table the FMU dispatches on; the packaged modelDescription.xml is this text with @GUID@
  replaced by a deterministic GUID (a name-based UUID of this text), so any change of the
  interface changes the GUID that fmi2Instantiate checks.

  Frame: the opening frame. x runs along the net axis from the opening towards the cod-end; the
  opening lies in the plane x = 0, centred on the axis; y and z are transverse.

  Value references: parameters 1-99, inputs 100-199, outputs 200-299, calculated parameters
  300-399; the mesh families, opening stiffness and profile: parameters 1400-1499, outputs
  1500-1599. They are unique across types and stable: add new variables, never renumber.
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="CodEnd"
  guid="@GUID@"
  description="Static equilibrium of a trawl cod-end net in a current (Le Dret, Lewandowski, Priour, Chagneau): knots and twines, the opening held on a closed curve, a polynomial twine law and flow loads. Every step warm-starts the solver from the previous equilibrium."
  author="codend"
  version="0.1.0"
  license="MIT"
  generationTool="codend build.rs"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="CodEnd"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <UnitDefinitions>
    <Unit name="1"/>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/></Unit>
    <Unit name="N.m/rad"><BaseUnit kg="1" m="2" s="-2" rad="-1"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusWarning" description="Warnings: the step succeeded but something is worth a look."/>
    <Category name="logStatusDiscard" description="Steps that returned fmi2Discard: no equilibrium reached at the new inputs; the previous one is kept."/>
    <Category name="logStatusError" description="Calls that returned fmi2Error: bad values, wrong call order, NULL pointers, unknown value references, initialisation failures."/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal (not used: every failure leaves the instance usable through fmi2SetFMUstate or fmi2Reset)."/>
    <Category name="logNonlinearSystems" description="The equilibrium solver: one line per Newton or CG iteration (energy, largest nodal residual force, step) and a summary per solve."/>
    <Category name="logSingularLinearSystems" description="Hessian factorisation trouble (tension-only twines make it singular where twines are slack)."/>
    <Category name="logAll" description="Everything above."/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>

  <ModelVariables>
    <!-- 1 --><ScalarVariable name="net.meshesAround" valueReference="1" causality="parameter" variability="fixed" initial="exact"
      description="Meshes around the circumference of the generated diamond-mesh cod-end (N). The largest opening radius the net reaches is N*meshSide/pi.">
      <Integer start="100" min="3" max="100000"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="net.meshesAlong" valueReference="2" causality="parameter" variability="fixed" initial="exact"
      description="Meshes along the generated cod-end (M): 2M knot rows plus the cod-end node.">
      <Integer start="52" min="1" max="100000"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="net.meshSide" valueReference="3" causality="parameter" variability="fixed" initial="exact"
      description="Mesh side = twine rest length l0 of the generated cod-end; must be finite and > 0.">
      <Real start="0.05" unit="m" min="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="net.file" valueReference="4" causality="parameter" variability="fixed" initial="exact"
      description="Optional net in the library's JSON net format (nodes, twines, fixed, loads) instead of the generator. A relative path resolves against the FMU's resources folder. Its fixed knots are taken to be on the opening of size (opening.a, opening.b) at initialisation; later opening inputs scale them in y and z. Empty: use the generator.">
      <String start=""/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="twine.k1" valueReference="5" causality="parameter" variability="fixed" initial="exact"
      description="Twine law: tension T(t) = k1 (t-1) + k2 (t-1)^2 + k3 (t-1)^3 for a stretch t = L/l0 > 1, zero when slack. k1 must be > 0.">
      <Real start="2777" unit="N"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="twine.k2" valueReference="6" causality="parameter" variability="fixed" initial="exact"
      description="Twine law, quadratic coefficient (see twine.k1). The law must stiffen for strains up to 100 %.">
      <Real start="-7884" unit="N"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="twine.k3" valueReference="7" causality="parameter" variability="fixed" initial="exact"
      description="Twine law, cubic coefficient (see twine.k1).">
      <Real start="86618" unit="N"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="opening.shape" valueReference="8" causality="parameter" variability="fixed" initial="exact"
      description="Opening shape: 1 ellipse with semi-axes (opening.a along y, opening.b along z); 2 rectangle with half-sides (opening.a, opening.b); 3 only four knots attached, at the ellipse points u = 0, 1/4, 1/2, 3/4. An Integer, not an Enumeration: some masters ignore FMI 2 enumerations.">
      <Integer start="1" min="1" max="3"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="loads.model" valueReference="9" causality="parameter" variability="fixed" initial="exact"
      description="Flow loads: 1 the paper's dead loads per knot (loads.dragPerKnot along the flow, loads.liftPerKnot radial, both scaled by (|U|/loads.referenceSpeed)^2); 2 the per-twine drag formula (3.2) F = 1/2 f rho Cd d l0 |U| U, half to each end knot, plus the same radial lift; 3 Morison drag on every twine from its current length L and direction e: F = 1/2 rho d L (Cn |Un| Un + Ct |Ut| Ut), Ut = (U.e)e, Un = U - Ut, half to each end knot, no lift (loads that follow the net: the equilibrium is solved by iterating on the loads, see solver.loadUpdates).">
      <Integer start="1" min="1" max="3"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="loads.dragPerKnot" valueReference="10" causality="parameter" variability="fixed" initial="exact"
      description="Loads model 1: drag on every free knot at the reference speed, along the flow; finite and >= 0.">
      <Real start="0.03" unit="N" min="0"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="loads.liftPerKnot" valueReference="11" causality="parameter" variability="fixed" initial="exact"
      description="Loads models 1 and 2: radial lift on every free knot at the reference speed (the cod-end node gets none); finite and >= 0.">
      <Real start="0.016" unit="N" min="0"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="loads.referenceSpeed" valueReference="12" causality="parameter" variability="fixed" initial="exact"
      description="Speed at which loads.dragPerKnot and loads.liftPerKnot hold; finite and > 0.">
      <Real start="1" unit="m/s" min="0"/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="twine.diameter" valueReference="13" causality="parameter" variability="fixed" initial="exact"
      description="Loads models 2 and 3: twine diameter d; finite and >= 0.">
      <Real start="0.004" unit="m" min="0"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="water.density" valueReference="14" causality="parameter" variability="fixed" initial="exact"
      description="Loads models 2 and 3 and the catch pressure: water density rho; finite and >= 0.">
      <Real start="1025" unit="kg/m3" min="0"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="loads.frictionCoefficient" valueReference="15" causality="parameter" variability="fixed" initial="exact"
      description="Loads model 2: twine friction coefficient f; finite and >= 0.">
      <Real start="0.08" unit="1" min="0"/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="loads.dragCoefficient" valueReference="16" causality="parameter" variability="fixed" initial="exact"
      description="Loads model 2: twine drag coefficient Cd; finite and >= 0.">
      <Real start="1.8" unit="1" min="0"/></ScalarVariable>
    <!-- 17 --><ScalarVariable name="solver.method" valueReference="17" causality="parameter" variability="fixed" initial="exact"
      description="Equilibrium solver: 1 damped Newton with the exact sparse Hessian (fast); 2 the paper's Polak-Ribiere conjugate gradient (slow baseline: raise solver.maxIterations to about 200000).">
      <Integer start="1" min="1" max="2"/></ScalarVariable>
    <!-- 18 --><ScalarVariable name="solver.tolerance" valueReference="18" causality="parameter" variability="fixed" initial="exact"
      description="A solve stops when the largest nodal residual force is below this; finite and > 0.">
      <Real start="1e-06" unit="N" min="0"/></ScalarVariable>
    <!-- 19 --><ScalarVariable name="solver.maxIterations" valueReference="19" causality="parameter" variability="fixed" initial="exact"
      description="Iteration cap per solve (Newton steps or CG directions). 200 is ample for Newton; CG needs far more (about 200000 on the paper net). A step that hits it is retried by continuation, then returns fmi2Discard.">
      <Integer start="200" min="1"/></ScalarVariable>
    <!-- 20 --><ScalarVariable name="solver.maxContinuationDepth" valueReference="20" causality="parameter" variability="fixed" initial="exact"
      description="Continuation: a step whose solve fails is retried by halving the input change, up to this many times in a row, before it returns fmi2Discard.">
      <Integer start="5" min="0" max="30"/></ScalarVariable>

    <!-- 21 --><ScalarVariable name="loads.normalCoefficient" valueReference="21" causality="parameter" variability="fixed" initial="exact"
      description="Loads model 3 (Morison): drag coefficient Cn of the flow normal to a twine; finite and >= 0.">
      <Real start="1.2" unit="1" min="0"/></ScalarVariable>
    <!-- 22 --><ScalarVariable name="loads.tangentialCoefficient" valueReference="22" causality="parameter" variability="fixed" initial="exact"
      description="Loads model 3 (Morison): drag coefficient Ct of the flow along a twine; finite and >= 0.">
      <Real start="0.1" unit="1" min="0"/></ScalarVariable>
    <!-- 23 --><ScalarVariable name="catch.pressureCoefficient" valueReference="23" causality="parameter" variability="fixed" initial="exact"
      description="Catch pressure p = 1/2 water.density catch.pressureCoefficient |U|^2, acting outwards on the netting behind the catch front (see catch.blockedMeshes); finite and >= 0.">
      <Real start="1.4" unit="1" min="0"/></ScalarVariable>
    <!-- 24 --><ScalarVariable name="solver.maxLoadUpdates" valueReference="24" causality="parameter" variability="fixed" initial="exact"
      description="Loads that follow the net (loads.model 3, a catch): most re-evaluations of the loads per solve; a solve whose residual stops falling or hits this is retried by continuation, then returns fmi2Discard.">
      <Integer start="500" min="1"/></ScalarVariable>
    <!-- 25 --><ScalarVariable name="solver.memoryLimit" valueReference="90" causality="parameter" variability="fixed" initial="exact"
      description="Memory the instance may take, MB. Everything that grows with the net (the net, the model, the initial guess, the solver workspaces with the Cholesky factor's fill, the saved FMU states) is sized before it is allocated; above this the call is refused with a message saying how much it needs (fmi2Error at initialisation, fmi2Discard in a step), instead of an allocation failure that would abort the host process.">
      <Integer start="2048" min="1"/></ScalarVariable>
    <!-- 26 --><ScalarVariable name="solver.maxSeconds" valueReference="91" causality="parameter" variability="fixed" initial="exact"
      description="Wall-clock budget of one solve (the first equilibrium with its initial guess, or one step with all its continuation sub-steps), checked once per solver iteration; 0 = no budget. A step that runs out returns fmi2Discard and keeps the previous equilibrium; an initialisation that runs out returns fmi2Error.">
      <Real start="0" unit="s" min="0"/></ScalarVariable>

    <!-- 27 --><ScalarVariable name="flow.x" valueReference="100" causality="input" variability="continuous"
      description="Water velocity relative to the opening frame, x (along the net axis).">
      <Real start="1" unit="m/s"/></ScalarVariable>
    <!-- 28 --><ScalarVariable name="flow.y" valueReference="101" causality="input" variability="continuous"
      description="Water velocity relative to the opening frame, y.">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <!-- 29 --><ScalarVariable name="flow.z" valueReference="102" causality="input" variability="continuous"
      description="Water velocity relative to the opening frame, z.">
      <Real start="0" unit="m/s"/></ScalarVariable>
    <!-- 30 --><ScalarVariable name="opening.a" valueReference="103" causality="input" variability="continuous"
      description="Opening semi-axis along y (ellipse, four knots) or half-side along y (rectangle); finite and > 0. An opening the net cannot reach makes the step return fmi2Discard.">
      <Real start="0.8" unit="m" min="0"/></ScalarVariable>
    <!-- 31 --><ScalarVariable name="opening.b" valueReference="104" causality="input" variability="continuous"
      description="Opening semi-axis along z (ellipse, four knots) or half-side along z (rectangle); finite and > 0.">
      <Real start="0.8" unit="m" min="0"/></ScalarVariable>
    <!-- 32 --><ScalarVariable name="catch.blockedMeshes" valueReference="105" causality="input" variability="continuous"
      description="Catch: mesh rows blocked, counted from the cod-end (0 = no catch; at most net.meshesAlong; fractional values blend linearly between whole rows). The catch front is knot row 2(M - n); the catch pressure acts on all netting between it and the cod-end node, and drag.x includes it. Needs a generated net (net.file empty).">
      <Real start="0" unit="1" min="0"/></ScalarVariable>

    <!-- 33 --><ScalarVariable name="codend.x" valueReference="200" causality="output" variability="continuous" initial="calculated"
      description="Cod-end node position, x: how far the net reaches behind the opening (for a net file: the free knot furthest along x).">
      <Real unit="m"/></ScalarVariable>
    <!-- 34 --><ScalarVariable name="codend.y" valueReference="201" causality="output" variability="continuous" initial="calculated"
      description="Cod-end node position, y.">
      <Real unit="m"/></ScalarVariable>
    <!-- 35 --><ScalarVariable name="codend.z" valueReference="202" causality="output" variability="continuous" initial="calculated"
      description="Cod-end node position, z.">
      <Real unit="m"/></ScalarVariable>
    <!-- 36 --><ScalarVariable name="drag.x" valueReference="203" causality="output" variability="continuous" initial="calculated"
      description="Force the net exerts on the opening (sum of the twine pulls on the fixed knots), x: what a warp or frame model receives. At equilibrium it equals the total flow load.">
      <Real unit="N"/></ScalarVariable>
    <!-- 37 --><ScalarVariable name="drag.y" valueReference="204" causality="output" variability="continuous" initial="calculated"
      description="Force the net exerts on the opening, y.">
      <Real unit="N"/></ScalarVariable>
    <!-- 38 --><ScalarVariable name="drag.z" valueReference="205" causality="output" variability="continuous" initial="calculated"
      description="Force the net exerts on the opening, z.">
      <Real unit="N"/></ScalarVariable>
    <!-- 39 --><ScalarVariable name="stretch.max" valueReference="206" causality="output" variability="continuous" initial="calculated"
      description="Largest twine stretch L/l0.">
      <Real unit="1"/></ScalarVariable>
    <!-- 40 --><ScalarVariable name="tension.max" valueReference="207" causality="output" variability="continuous" initial="calculated"
      description="Largest twine tension.">
      <Real unit="N"/></ScalarVariable>
    <!-- 41 --><ScalarVariable name="solver.iterations" valueReference="208" causality="output" variability="discrete" initial="calculated"
      description="Solver iterations of the last step (all continuation sub-steps); 0 when the inputs had not changed and the step did no solve.">
      <Integer/></ScalarVariable>
    <!-- 42 --><ScalarVariable name="solver.residual" valueReference="209" causality="output" variability="continuous" initial="calculated"
      description="Largest nodal residual force of the current equilibrium (recomputed from the positions, independent of the solver).">
      <Real unit="N"/></ScalarVariable>
    <!-- 43 --><ScalarVariable name="solver.converged" valueReference="210" causality="output" variability="discrete" initial="calculated"
      description="Whether the last step ended at an equilibrium within solver.tolerance (false after a step that returned fmi2Discard; the outputs then still describe the previous equilibrium).">
      <Boolean/></ScalarVariable>
    <!-- 44 --><ScalarVariable name="net.length" valueReference="211" causality="output" variability="continuous" initial="calculated"
      description="Length of the net behind the opening: the largest knot x.">
      <Real unit="m"/></ScalarVariable>
    <!-- 45 --><ScalarVariable name="net.maxRadius" valueReference="212" causality="output" variability="continuous" initial="calculated"
      description="Largest knot distance from the net axis.">
      <Real unit="m"/></ScalarVariable>
    <!-- 46 --><ScalarVariable name="energy" valueReference="213" causality="output" variability="continuous" initial="calculated"
      description="Total energy of the equilibrium: twine elastic energy minus the work of the flow loads.">
      <Real unit="J"/></ScalarVariable>
    <!-- 47 --><ScalarVariable name="solver.substeps" valueReference="214" causality="output" variability="discrete" initial="calculated"
      description="Solves done in the last step: 1 normally, more when continuation split a large input change, 0 when the step did no solve.">
      <Integer/></ScalarVariable>
    <!-- 48 --><ScalarVariable name="solver.slackTwines" valueReference="215" causality="output" variability="discrete" initial="calculated"
      description="Twines of the current equilibrium that are slack (L &lt;= l0, no tension).">
      <Integer/></ScalarVariable>
    <!-- 49 --><ScalarVariable name="solver.solveTime" valueReference="216" causality="output" variability="continuous" initial="calculated"
      description="Wall-clock time of the last step's solve (0 when it did no solve). Differs from run to run: leave it out of reproducibility checks.">
      <Real unit="s"/></ScalarVariable>
    <!-- 50 --><ScalarVariable name="catch.frontRadius" valueReference="217" causality="output" variability="continuous" initial="calculated"
      description="Mean distance from the net axis of the knots of the catch front (knot row 2(M - catch.blockedMeshes)); 0 without a catch.">
      <Real unit="m"/></ScalarVariable>
    <!-- 51 --><ScalarVariable name="solver.loadUpdates" valueReference="218" causality="output" variability="discrete" initial="calculated"
      description="Re-evaluations of the loads in the last step's solve (loads that follow the net: loads.model 3 or a catch); 0 for dead loads.">
      <Integer/></ScalarVariable>

    <!-- 52 --><ScalarVariable name="net.nodes" valueReference="300" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Knots of the net, fixed ones included.">
      <Integer/></ScalarVariable>
    <!-- 53 --><ScalarVariable name="net.twines" valueReference="301" causality="calculatedParameter" variability="fixed" initial="calculated"
      description="Twines of the net.">
      <Integer/></ScalarVariable>
    <!-- 54 --><ScalarVariable name="solver.relativeTolerance" valueReference="25" causality="parameter" variability="fixed" initial="exact"
      description="Tolerance relative to the largest nodal load of the step (0: off). When set, a solve stops at the smaller of solver.tolerance and solver.relativeTolerance times the largest nodal load, but not below the rounding floor of the residual (16 machine epsilons times twine.k1 / net.meshSide times the net's extent): solver.tolerance governs at towing speeds, the relative tolerance at low flow, where 1e-6 N would exceed the loads themselves (0.05 m/s: 7.5e-5 N per knot under the paper's loads).">
      <Real start="0" unit="1" min="0"/></ScalarVariable>

    <!-- 55 --><ScalarVariable name="net.meshType" valueReference="1400" causality="parameter" variability="fixed" initial="exact"
      description="Netting of the generated cod-end: 1 diamond (T0, the paper's net: 2M knot rows of N knots); 2 T90, diamond netting turned by 90 degrees with each knot a bar of net.knotSide around the circumference (hexagonal meshes with two sides perpendicular to the axis; 2M rows of N bars, 4MN+1 nodes); 3 square meshes (twines along and around; M rows of N knots). Exact conventions in the README (The net convention). An Integer, not an Enumeration: some masters ignore FMI 2 enumerations.">
      <Integer start="1" min="1" max="3"/></ScalarVariable>
    <!-- 56 --><ScalarVariable name="net.knotSide" valueReference="1401" causality="parameter" variability="fixed" initial="exact"
      description="net.meshType 2 (T90): length of the knot bar, the rest length of the twine joining the two ends of each knot; finite and &gt; 0. Ignored by the other mesh types.">
      <Real start="0.01" unit="m" min="0"/></ScalarVariable>
    <!-- 57 --><ScalarVariable name="twine.openingStiffness" valueReference="1402" causality="parameter" variability="fixed" initial="exact"
      description="Mesh-opening stiffness k_b of the knots: an energy 1/2 k_b (theta - theta0)^2 w(t_a) w(t_b) at every mesh corner (two twines consecutive around a knot), theta the angle between them, w the fade of a slack twine's bending in its chord's stretch t (1 taut, 0 below half its rest length, a smoothstep between), theta0 its value in the unloaded square-open netting (90 degrees; T90: 90 between the twines, 135 between a twine and the knot bar). 0: none, and no cost. Finite and &gt;= 0; generated nets only.">
      <Real start="0" unit="N.m/rad" min="0"/></ScalarVariable>
    <!-- 58 --><ScalarVariable name="profile.stations" valueReference="1403" causality="parameter" variability="fixed" initial="exact"
      description="Stations of the profile.* outputs: S stations spread evenly over the knot rows, station s = 1..S at row round((s-1)(R-1)/(S-1)) of the R rows (station 1 the opening, station S the last row before the cod-end node; one station: the opening). The outputs of stations beyond S are 0.">
      <Integer start="10" min="1" max="10"/></ScalarVariable>
    <!-- 59 --><ScalarVariable name="profile.x[1]" valueReference="1500" causality="output" variability="continuous" initial="calculated"
      description="Profile station 1 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 60 --><ScalarVariable name="profile.x[2]" valueReference="1501" causality="output" variability="continuous" initial="calculated"
      description="Profile station 2 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 61 --><ScalarVariable name="profile.x[3]" valueReference="1502" causality="output" variability="continuous" initial="calculated"
      description="Profile station 3 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 62 --><ScalarVariable name="profile.x[4]" valueReference="1503" causality="output" variability="continuous" initial="calculated"
      description="Profile station 4 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 63 --><ScalarVariable name="profile.x[5]" valueReference="1504" causality="output" variability="continuous" initial="calculated"
      description="Profile station 5 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 64 --><ScalarVariable name="profile.x[6]" valueReference="1505" causality="output" variability="continuous" initial="calculated"
      description="Profile station 6 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 65 --><ScalarVariable name="profile.x[7]" valueReference="1506" causality="output" variability="continuous" initial="calculated"
      description="Profile station 7 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 66 --><ScalarVariable name="profile.x[8]" valueReference="1507" causality="output" variability="continuous" initial="calculated"
      description="Profile station 8 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 67 --><ScalarVariable name="profile.x[9]" valueReference="1508" causality="output" variability="continuous" initial="calculated"
      description="Profile station 9 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 68 --><ScalarVariable name="profile.x[10]" valueReference="1509" causality="output" variability="continuous" initial="calculated"
      description="Profile station 10 (see profile.stations): mean x of its knot row; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 69 --><ScalarVariable name="profile.radius[1]" valueReference="1510" causality="output" variability="continuous" initial="calculated"
      description="Profile station 1: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 70 --><ScalarVariable name="profile.radius[2]" valueReference="1511" causality="output" variability="continuous" initial="calculated"
      description="Profile station 2: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 71 --><ScalarVariable name="profile.radius[3]" valueReference="1512" causality="output" variability="continuous" initial="calculated"
      description="Profile station 3: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 72 --><ScalarVariable name="profile.radius[4]" valueReference="1513" causality="output" variability="continuous" initial="calculated"
      description="Profile station 4: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 73 --><ScalarVariable name="profile.radius[5]" valueReference="1514" causality="output" variability="continuous" initial="calculated"
      description="Profile station 5: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 74 --><ScalarVariable name="profile.radius[6]" valueReference="1515" causality="output" variability="continuous" initial="calculated"
      description="Profile station 6: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 75 --><ScalarVariable name="profile.radius[7]" valueReference="1516" causality="output" variability="continuous" initial="calculated"
      description="Profile station 7: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 76 --><ScalarVariable name="profile.radius[8]" valueReference="1517" causality="output" variability="continuous" initial="calculated"
      description="Profile station 8: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 77 --><ScalarVariable name="profile.radius[9]" valueReference="1518" causality="output" variability="continuous" initial="calculated"
      description="Profile station 9: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 78 --><ScalarVariable name="profile.radius[10]" valueReference="1519" causality="output" variability="continuous" initial="calculated"
      description="Profile station 10: mean distance of its knot row's knots from the net axis; 0 beyond profile.stations or for a net file.">
      <Real unit="m"/></ScalarVariable>
    <!-- 79 --><ScalarVariable name="profile.openingAngle[1]" valueReference="1520" causality="output" variability="continuous" initial="calculated"
      description="Profile station 1: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 80 --><ScalarVariable name="profile.openingAngle[2]" valueReference="1521" causality="output" variability="continuous" initial="calculated"
      description="Profile station 2: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 81 --><ScalarVariable name="profile.openingAngle[3]" valueReference="1522" causality="output" variability="continuous" initial="calculated"
      description="Profile station 3: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 82 --><ScalarVariable name="profile.openingAngle[4]" valueReference="1523" causality="output" variability="continuous" initial="calculated"
      description="Profile station 4: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 83 --><ScalarVariable name="profile.openingAngle[5]" valueReference="1524" causality="output" variability="continuous" initial="calculated"
      description="Profile station 5: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 84 --><ScalarVariable name="profile.openingAngle[6]" valueReference="1525" causality="output" variability="continuous" initial="calculated"
      description="Profile station 6: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 85 --><ScalarVariable name="profile.openingAngle[7]" valueReference="1526" causality="output" variability="continuous" initial="calculated"
      description="Profile station 7: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 86 --><ScalarVariable name="profile.openingAngle[8]" valueReference="1527" causality="output" variability="continuous" initial="calculated"
      description="Profile station 8: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 87 --><ScalarVariable name="profile.openingAngle[9]" valueReference="1528" causality="output" variability="continuous" initial="calculated"
      description="Profile station 9: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 88 --><ScalarVariable name="profile.openingAngle[10]" valueReference="1529" causality="output" variability="continuous" initial="calculated"
      description="Profile station 10: mean opening angle of its knot row's meshes (diamond: the angle between a knot's two downstream twines and between its two upstream ones, 0 closed along the axis, pi/2 square-open; T90: 2 theta - pi, theta the angle between a knot bar and its downstream twine; square: the angle between a knot's around twine and its downstream twine); 0 beyond profile.stations or for a net file.">
      <Real unit="rad"/></ScalarVariable>
    <!-- 89 --><ScalarVariable name="catch.frontOpeningAngle" valueReference="1530" causality="output" variability="continuous" initial="calculated"
      description="Mean opening angle (as profile.openingAngle) of the meshes of the catch front's knot row (blended between whole rows like catch.frontRadius); 0 without a catch.">
      <Real unit="rad"/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="33" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="34" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="35" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="36" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="37" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="38" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="39" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="40" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="45" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="46" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="51"/>
      <Unknown index="59" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="60" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="61" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="62" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="63" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="64" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="65" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="66" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="67" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="68" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="69" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="70" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="71" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="72" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="73" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="74" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="75" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="76" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="77" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="78" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="79" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="80" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="81" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="82" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="83" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="84" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="85" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="86" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="87" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="88" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="89" dependencies="27 28 29 30 31 32" dependenciesKind="dependent dependent dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="59"/>
      <Unknown index="60"/>
      <Unknown index="61"/>
      <Unknown index="62"/>
      <Unknown index="63"/>
      <Unknown index="64"/>
      <Unknown index="65"/>
      <Unknown index="66"/>
      <Unknown index="67"/>
      <Unknown index="68"/>
      <Unknown index="69"/>
      <Unknown index="70"/>
      <Unknown index="71"/>
      <Unknown index="72"/>
      <Unknown index="73"/>
      <Unknown index="74"/>
      <Unknown index="75"/>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
