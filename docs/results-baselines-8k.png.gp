# cosil plot: redraw with  gnuplot results-baselines-8k.png.gp
set terminal pngcairo size 1120,386 font "DejaVu Sans,10" noenhanced
set output "results-baselines-8k.png"
set grid
set key noenhanced font ",8"
set multiplot layout 1,2 title "Baselines at the short budgets (Car-Flag 8,000 / Bumps-1D 10,000 steps, rho 0.25), 4 seeds each"
set title "bumps-1d"
set xlabel "environment steps"
set ylabel "success rate"
set key below left horizontal maxcols 2
set yrange [-0.02:1.02]
unset logscale y
plot "results-baselines-8k.png.dat" index 0 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 0 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-baselines-8k.png.dat" index 1 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 1 using 1:2 with lines lw 2 lc rgb "#D55E00" title "bc+sac (4 seeds)", \
     "results-baselines-8k.png.dat" index 2 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 2 using 1:2 with lines lw 2 lc rgb "#009E73" title "bc2sac (4 seeds)", \
     "results-baselines-8k.png.dat" index 3 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 3 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "dagger (4 seeds)", \
     "results-baselines-8k.png.dat" index 4 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 4 using 1:2 with lines lw 2 lc rgb "#E69F00" title "sac, memory none (4 seeds)", \
     0.83 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0.19 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
set title "car-flag"
set xlabel "environment steps"
set ylabel "success rate"
set key below left horizontal maxcols 2
set yrange [-0.02:1.02]
unset logscale y
plot "results-baselines-8k.png.dat" index 5 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#0072B2" fs transparent solid 0.18 noborder notitle, \
     '' index 5 using 1:2 with lines lw 2 lc rgb "#0072B2" title "adv-off (4 seeds)", \
     "results-baselines-8k.png.dat" index 6 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#D55E00" fs transparent solid 0.18 noborder notitle, \
     '' index 6 using 1:2 with lines lw 2 lc rgb "#D55E00" title "bc+sac (4 seeds)", \
     "results-baselines-8k.png.dat" index 7 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#009E73" fs transparent solid 0.18 noborder notitle, \
     '' index 7 using 1:2 with lines lw 2 lc rgb "#009E73" title "bc2sac (4 seeds)", \
     "results-baselines-8k.png.dat" index 8 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#CC79A7" fs transparent solid 0.18 noborder notitle, \
     '' index 8 using 1:2 with lines lw 2 lc rgb "#CC79A7" title "dagger (4 seeds)", \
     "results-baselines-8k.png.dat" index 9 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#E69F00" fs transparent solid 0.18 noborder notitle, \
     '' index 9 using 1:2 with lines lw 2 lc rgb "#E69F00" title "sac, memory none (4 seeds)", \
     "results-baselines-8k.png.dat" index 10 using 1:($2-$3):($2+$3) with filledcurves lc rgb "#56B4E9" fs transparent solid 0.18 noborder notitle, \
     '' index 10 using 1:2 with lines lw 2 lc rgb "#56B4E9" title "td3 (4 seeds)", \
     0.42 with lines dt 2 lw 1.5 lc rgb "black" title "state expert", \
     0.115 with lines dt 3 lw 1.5 lc rgb "gray40" title "uniform random"
unset multiplot
